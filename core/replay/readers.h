// Readers: the per-format row parsers behind parse_dataset, and the cycle grouping they share.
// Internal to core/replay. Pure functions and single-use collectors; not thread-safe per collector.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "core/replay/dataset.h"
#include "core/replay/dataset_error.h"
#include "core/replay/delimited_text.h"

namespace qprio::replay::detail {

// The header's column names, looked up by name.
struct Header {
  std::size_t line = 0;
  std::vector<std::string> names;

  std::optional<std::size_t> find(std::string_view name) const;
  // The column's index, or a DatasetError naming the format that needs it.
  std::size_t require(std::string_view name, Format format) const;
};

// Splits the header line; rejects empty and duplicate names.
Header read_header(std::string_view line, std::size_t line_number, char delimiter);

// Groups rows into cycles by key in order of first appearance; a key seen before rejoins its cycle.
class CycleCollector {
 public:
  // Appends a result to the key's cycle and returns it for the caller to fill in (valid until the next add).
  tcp::TestResult& add(std::string_view key, std::size_t line);
  // The index of the key's cycle, created (empty) when the key is new.
  std::size_t cycle_index(std::string_view key, std::size_t line);
  Dataset finish(Format format, std::size_t rows) &&;

 private:
  std::vector<Cycle> cycles_;
  std::unordered_map<std::string, std::size_t> index_;
  std::size_t last_ = static_cast<std::size_t>(-1);
};

// Row checks shared by the readers; each throws DatasetError(line, ...) with the column's name.
void check_field_count(const text::FieldSplitter& row, const Header& header, std::size_t line);
double number_field(std::string_view field, std::string_view column, std::size_t line);
double duration_field(std::string_view field, std::string_view column, std::size_t line);
std::string_view key_field(std::string_view field, std::string_view column, std::string_view what, std::size_t line);

// Splits every non-blank RFC 4180 record after the header (a quoted field may hold line breaks), checks
// its field count and hands its fields and the 1-based line it starts on to on_row(fields, line);
// returns how many rows it visited.
template <class OnRow>
std::size_t for_each_row(text::LineCursor& lines, const Header& header, char delimiter, OnRow&& on_row) {
  text::FieldSplitter row(delimiter);
  std::size_t rows = 0;
  std::string_view line;
  while (lines.next_record(line, delimiter)) {
    if (text::trim(line).empty()) continue;
    const std::size_t n = lines.line_number();
    if (auto error = row.split(line)) throw DatasetError(n, *error);
    check_field_count(row, header, n);
    on_row(row.fields(), n);
    ++rows;
  }
  return rows;
}

// Each reader consumes the rows after the header. Blank lines are skipped.
Dataset read_tp_rl(text::LineCursor& lines, const Header& header);
Dataset read_retecs(text::LineCursor& lines, const Header& header, char delimiter);
Dataset read_qprio_csv(text::LineCursor& lines, const Header& header);
// JSON Lines: every non-blank line from the first one on (no header) is one cycle's object.
Dataset read_jsonl(text::LineCursor& lines, std::string_view first_line, std::size_t first_line_number);

// The bytes of a gzip stream, inflated; DatasetError(0, ...) when it is corrupt or truncated.
std::string gunzip(std::string_view compressed);
inline bool is_gzip(std::string_view bytes) noexcept {
  return bytes.size() >= 2 && static_cast<unsigned char>(bytes[0]) == 0x1f && static_cast<unsigned char>(bytes[1]) == 0x8b;
}

}  // namespace qprio::replay::detail
