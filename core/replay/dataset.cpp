#include "core/replay/dataset.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "core/replay/readers.h"

namespace qprio::replay {

namespace detail {

std::optional<std::size_t> Header::find(std::string_view name) const {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return i;
  return std::nullopt;
}

std::size_t Header::require(std::string_view name, Format format) const {
  if (auto index = find(name)) return *index;
  throw DatasetError(line, "bad header: the " + std::string(to_string(format)) + " format needs a column '" +
                               std::string(name) + "'");
}

Header read_header(std::string_view line, std::size_t line_number, char delimiter) {
  text::FieldSplitter splitter(delimiter);
  if (auto error = splitter.split(line)) throw DatasetError(line_number, "bad header: " + *error);
  Header header;
  header.line = line_number;
  for (std::string_view field : splitter.fields()) {
    const std::string_view name = text::trim(field);
    if (name.empty())
      throw DatasetError(line_number, "bad header: column " + std::to_string(header.names.size() + 1) + " has no name");
    if (header.find(name))
      throw DatasetError(line_number, "bad header: column " + text::quote_for_message(name) + " appears twice");
    header.names.emplace_back(name);
  }
  return header;
}

tcp::TestResult& CycleCollector::add(std::string_view key, std::size_t line) {
  return cycles_[cycle_index(key, line)].results.emplace_back();
}

std::size_t CycleCollector::cycle_index(std::string_view key, std::size_t line) {
  // Rows of one cycle are almost always contiguous: check the current cycle before hashing.
  if (last_ >= cycles_.size() || cycles_[last_].id != key) {
    auto [it, inserted] = index_.try_emplace(std::string(key), cycles_.size());
    if (inserted) {
      Cycle cycle;
      cycle.id = std::string(key);
      cycle.first_line = line;
      cycles_.push_back(std::move(cycle));
    }
    last_ = it->second;
  }
  return last_;
}

Dataset CycleCollector::finish(Format format, std::size_t rows) && {
  Dataset dataset;
  dataset.format = format;
  dataset.cycles = std::move(cycles_);
  dataset.rows = rows;
  return dataset;
}

void check_field_count(const text::FieldSplitter& row, const Header& header, std::size_t line) {
  if (row.fields().size() != header.names.size())
    throw DatasetError(line, "wrong column count: expected " + std::to_string(header.names.size()) +
                                 " fields as in the header, found " + std::to_string(row.fields().size()));
}

double number_field(std::string_view field, std::string_view column, std::size_t line) {
  const auto value = text::parse_number(field);
  if (!value)
    throw DatasetError(line, "column '" + std::string(column) + "': " + text::quote_for_message(field) +
                                 " is not a number");
  if (!std::isfinite(*value))
    throw DatasetError(line, "column '" + std::string(column) + "': " + text::quote_for_message(field) +
                                 " is not a finite number");
  return *value;
}

double duration_field(std::string_view field, std::string_view column, std::size_t line) {
  const double value = number_field(field, column, line);
  if (value < 0.0)
    throw DatasetError(line, "column '" + std::string(column) + "': duration " + text::quote_for_message(field) +
                                 " is negative");
  return value;
}

std::string_view key_field(std::string_view field, std::string_view column, std::string_view what, std::size_t line) {
  const std::string_view key = text::trim(field);
  if (key.empty()) throw DatasetError(line, "column '" + std::string(column) + "': empty " + std::string(what));
  return key;
}

}  // namespace detail

Dataset parse_dataset(std::string_view text, Format format) {
  text::LineCursor lines(text);
  std::string_view header_line;
  bool found = false;
  while (lines.next(header_line)) {
    if (!text::trim(header_line).empty()) {
      found = true;
      break;
    }
  }
  if (!found) throw DatasetError(1, "empty file: expected a header line");
  const std::size_t header_number = lines.line_number();

  if (format == Format::automatic) {
    const auto detected = detect_format(header_line);
    if (!detected)
      throw DatasetError(header_number,
                         "bad header: not a known format (qprio csv 'cycle,test,verdict,duration[,feature...]', "
                         "tp_rl 'test_class_name,cycle_id,...,current_failures,...,time,...' or RETECS "
                         "'Id;Name;Duration;CalcPrio;LastRun;LastResults;Verdict;Cycle', or JSON Lines of cycles)");
    format = *detected;
  }

  Dataset dataset;
  switch (format) {
    case Format::jsonl:
      dataset = detail::read_jsonl(lines, header_line, header_number);
      break;
    case Format::tp_rl:
      dataset = detail::read_tp_rl(lines, detail::read_header(header_line, header_number, ','));
      break;
    case Format::retecs: {
      // The original file uses semicolons; the additional-features variant uses commas.
      const char delimiter = header_line.find(';') != std::string_view::npos ? ';' : ',';
      dataset = detail::read_retecs(lines, detail::read_header(header_line, header_number, delimiter), delimiter);
      break;
    }
    case Format::csv:
      dataset = detail::read_qprio_csv(lines, detail::read_header(header_line, header_number, ','));
      break;
    case Format::automatic:
      break;
  }
  if (dataset.rows == 0) throw DatasetError(header_number, "no data rows after the header");
  return dataset;
}

Dataset read_dataset(const std::filesystem::path& path, Format format) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status)) throw DatasetError(0, "no such file");
  if (std::filesystem::is_directory(status)) throw DatasetError(0, "is a directory, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DatasetError(0, "cannot open the file for reading");
  std::ostringstream contents;
  contents << in.rdbuf();  // also works for pipes, which cannot be sized up front
  if (in.bad()) throw DatasetError(0, "reading the file failed");
  if (detail::is_gzip(contents.view())) return parse_dataset(detail::gunzip(contents.view()), format);
  return parse_dataset(contents.view(), format);
}

}  // namespace qprio::replay
