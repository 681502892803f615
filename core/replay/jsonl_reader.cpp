// The JSON Lines reader: one cycle per line, the body of a `POST .../cycles` plus its changed files
// ({"cycle": ..., "revision": ..., "changed_files": [...], "results": [{"test", "verdict", "duration",
// "file"}]}), oldest first; and gzip inflation for every format.
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "core/replay/readers.h"

namespace qprio::replay::detail {

namespace {

using nlohmann::json;

const json& member(const json& object, const char* name, std::size_t line) {
  auto it = object.find(name);
  if (it == object.end()) throw DatasetError(line, std::string("missing field '") + name + "'");
  return *it;
}

std::string string_field(const json& value, const std::string& field, std::size_t line) {
  if (!value.is_string()) throw DatasetError(line, "field '" + field + "' is not a string");
  std::string s = value.get<std::string>();
  if (s.empty()) throw DatasetError(line, "field '" + field + "' is empty");
  return s;
}

void read_cycle(const json& object, std::size_t line, CycleCollector& cycles, std::size_t& rows,
                std::vector<std::vector<std::string>>& changes) {
  if (!object.is_object()) throw DatasetError(line, "a line must hold one JSON object");
  const std::string id = string_field(member(object, "cycle", line), "cycle", line);
  const json& results = member(object, "results", line);
  const std::size_t index = cycles.cycle_index(id, line);
  if (!results.is_array()) throw DatasetError(line, "field 'results' is not an array");
  std::vector<std::string> changed;
  if (auto it = object.find("changed_files"); it != object.end()) {
    if (!it->is_array()) throw DatasetError(line, "field 'changed_files' is not an array");
    changed.reserve(it->size());
    for (std::size_t k = 0; k < it->size(); ++k)
      changed.push_back(string_field((*it)[k], "changed_files[" + std::to_string(k) + "]", line));
  }
  for (std::size_t k = 0; k < results.size(); ++k) {
    const json& r = results[k];
    const std::string at = "results[" + std::to_string(k) + "]";
    if (!r.is_object()) throw DatasetError(line, "field '" + at + "' is not an object");
    tcp::TestResult& result = cycles.add(id, line);
    result.test = string_field(member(r, "test", line), at + ".test", line);
    const std::string verdict = string_field(member(r, "verdict", line), at + ".verdict", line);
    const auto v = tcp::parse_verdict(verdict);
    if (!v) throw DatasetError(line, "field '" + at + ".verdict': unknown verdict '" + verdict + "'");
    result.verdict = *v;
    if (auto d = r.find("duration"); d != r.end()) {
      if (!d->is_number() || !std::isfinite(d->get<double>()) || d->get<double>() < 0.0)
        throw DatasetError(line, "field '" + at + ".duration' is not a finite number >= 0");
      result.duration = d->get<double>();
    }
    if (auto f = r.find("file"); f != r.end() && !f->is_null()) result.file = string_field(*f, at + ".file", line);
    ++rows;
  }
  // A cycle id seen before rejoins its cycle (as in the other formats); its changes add to the cycle's.
  if (changes.size() <= index) changes.resize(index + 1);
  auto& into = changes[index];
  into.insert(into.end(), std::make_move_iterator(changed.begin()), std::make_move_iterator(changed.end()));
}

}  // namespace

Dataset read_jsonl(text::LineCursor& lines, std::string_view first_line, std::size_t first_line_number) {
  CycleCollector cycles;
  std::vector<std::vector<std::string>> changes;
  std::size_t rows = 0;
  auto parse_line = [&](std::string_view text, std::size_t line) {
    json object = json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/false);
    if (object.is_discarded()) throw DatasetError(line, "not valid JSON");
    read_cycle(object, line, cycles, rows, changes);
  };
  parse_line(first_line, first_line_number);
  std::string_view line;
  while (lines.next(line)) {
    if (text::trim(line).empty()) continue;
    parse_line(line, lines.line_number());
  }
  Dataset dataset = std::move(cycles).finish(Format::jsonl, rows);
  for (std::size_t c = 0; c < dataset.cycles.size() && c < changes.size(); ++c)
    dataset.cycles[c].changed_files = std::move(changes[c]);
  return dataset;
}

std::string gunzip(std::string_view compressed) {
  z_stream stream{};
  // 16 + MAX_WBITS: a gzip header, not a raw zlib stream.
  if (inflateInit2(&stream, 16 + MAX_WBITS) != Z_OK) throw DatasetError(0, "cannot start gzip decompression");
  struct End {
    z_stream* s;
    ~End() { inflateEnd(s); }
  } end{&stream};
  stream.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(compressed.data()));
  stream.avail_in = static_cast<uInt>(compressed.size());
  std::string out;
  char buffer[1 << 16];
  int rc = Z_OK;
  while (rc != Z_STREAM_END) {
    stream.next_out = reinterpret_cast<Bytef*>(buffer);
    stream.avail_out = sizeof buffer;
    rc = inflate(&stream, Z_NO_FLUSH);
    if (rc != Z_OK && rc != Z_STREAM_END)
      throw DatasetError(0, std::string("corrupt gzip stream: ") + (stream.msg ? stream.msg : "inflate failed"));
    out.append(buffer, sizeof buffer - stream.avail_out);
    if (rc == Z_OK && stream.avail_in == 0 && stream.avail_out != 0)
      throw DatasetError(0, "truncated gzip stream");
    // Concatenated gzip members (what `cat a.gz b.gz` makes) continue as one stream.
    if (rc == Z_STREAM_END && stream.avail_in > 0) {
      if (inflateReset(&stream) != Z_OK) throw DatasetError(0, "corrupt gzip stream");
      rc = Z_OK;
    }
  }
  return out;
}

}  // namespace qprio::replay::detail
