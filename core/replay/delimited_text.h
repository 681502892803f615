// Delimited text: line iteration, field splitting with RFC 4180 quotes, and strict number parsing
// for the dataset readers. Stateless functions plus a per-reader scratch object; not thread-safe per object.
#pragma once

#include <cstddef>
#include <deque>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace qprio::replay::text {

// Walks `text` line by line or record by record (LF or CRLF), counting 1-based line numbers; strips a
// UTF-8 BOM.
class LineCursor {
 public:
  explicit LineCursor(std::string_view text) noexcept;
  // The next physical line without its terminator; false at the end of the text.
  bool next(std::string_view& line) noexcept;
  // The next RFC 4180 record without its terminator: like next(), except that a line break inside a
  // quoted field (one that opens with '"' right after a delimiter or at the start of the record)
  // belongs to the field, so the record runs on to the first line break outside quotes. An
  // unterminated quote runs to the end of the text (FieldSplitter then reports it).
  bool next_record(std::string_view& record, char delimiter) noexcept;
  // The line the last line or record returned starts on.
  std::size_t line_number() const noexcept { return line_; }

 private:
  std::string_view rest_;
  std::size_t line_ = 0;       // first line of the last line/record returned
  std::size_t next_line_ = 1;  // line the rest of the text starts on
  bool done_ = false;
};

// Splits one line into fields. Quoted fields may contain the delimiter and doubled quotes.
// Reuses its buffers, so a reader keeps one splitter for the whole file (no per-row allocation
// once warmed up). Fields stay valid until the next split.
class FieldSplitter {
 public:
  explicit FieldSplitter(char delimiter) noexcept : delimiter_(delimiter) {}
  // Returns an error message for an unterminated or misplaced quote, empty on success.
  std::optional<std::string> split(std::string_view line);
  const std::vector<std::string_view>& fields() const noexcept { return fields_; }
  char delimiter() const noexcept { return delimiter_; }

 private:
  char delimiter_;
  std::vector<std::string_view> fields_;
  std::deque<std::string> unescaped_;  // storage for quoted fields that contained doubled quotes
};

std::string_view trim(std::string_view s) noexcept;

// A whole field as a finite or non-finite double (surrounding blanks allowed); empty when not a number.
std::optional<double> parse_number(std::string_view field) noexcept;

// Renders a field for an error message (quoted, shortened when long).
std::string quote_for_message(std::string_view field);

}  // namespace qprio::replay::text
