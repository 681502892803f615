#include "core/replay/delimited_text.h"

#include <charconv>
#include <system_error>

namespace qprio::replay::text {

LineCursor::LineCursor(std::string_view text) noexcept : rest_(text) {
  constexpr std::string_view bom = "\xEF\xBB\xBF";
  if (rest_.substr(0, bom.size()) == bom) rest_.remove_prefix(bom.size());
}

bool LineCursor::next(std::string_view& line) noexcept {
  if (done_) return false;
  const std::size_t end = rest_.find('\n');
  if (end == std::string_view::npos) {
    done_ = true;
    if (rest_.empty()) return false;  // the text ended with a newline
    line = rest_;
    rest_ = {};
  } else {
    line = rest_.substr(0, end);
    rest_.remove_prefix(end + 1);
  }
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  line_ = next_line_++;
  return true;
}

bool LineCursor::next_record(std::string_view& record, char delimiter) noexcept {
  if (done_) return false;
  bool in_quotes = false;
  bool at_field_start = true;
  std::size_t breaks_inside = 0;  // line breaks inside quoted fields
  std::size_t end = std::string_view::npos;
  for (std::size_t i = 0; i < rest_.size(); ++i) {
    const char c = rest_[i];
    if (in_quotes) {
      if (c == '"') {
        if (i + 1 < rest_.size() && rest_[i + 1] == '"') {
          ++i;  // a doubled quote stays inside the field
        } else {
          in_quotes = false;
        }
      } else if (c == '\n') {
        ++breaks_inside;
      }
      continue;
    }
    if (c == '\n') {
      end = i;
      break;
    }
    if (c == '"' && at_field_start) {
      in_quotes = true;
      at_field_start = false;
    } else {
      at_field_start = (c == delimiter);
    }
  }
  if (end == std::string_view::npos) {
    done_ = true;
    if (rest_.empty()) return false;
    record = rest_;
    rest_ = {};
  } else {
    record = rest_.substr(0, end);
    rest_.remove_prefix(end + 1);
  }
  if (!record.empty() && record.back() == '\r') record.remove_suffix(1);
  line_ = next_line_;
  next_line_ += 1 + breaks_inside;
  return true;
}

std::optional<std::string> FieldSplitter::split(std::string_view line) {
  fields_.clear();
  unescaped_.clear();
  std::size_t pos = 0;
  while (true) {
    if (pos < line.size() && line[pos] == '"') {
      const std::size_t open = pos;
      std::size_t scan = pos + 1;
      bool doubled = false;
      std::size_t close = std::string_view::npos;
      while (scan < line.size()) {
        if (line[scan] == '"') {
          if (scan + 1 < line.size() && line[scan + 1] == '"') {
            doubled = true;
            scan += 2;
            continue;
          }
          close = scan;
          break;
        }
        ++scan;
      }
      if (close == std::string_view::npos)
        return "unterminated quoted field starting at character " + std::to_string(open + 1);
      std::string_view inner = line.substr(open + 1, close - open - 1);
      if (doubled) {
        std::string& store = unescaped_.emplace_back();
        for (std::size_t i = 0; i < inner.size(); ++i) {
          store.push_back(inner[i]);
          if (inner[i] == '"') ++i;
        }
        inner = store;
      }
      fields_.push_back(inner);
      pos = close + 1;
      if (pos == line.size()) return std::nullopt;
      if (line[pos] != delimiter_)
        return "unexpected character after a closing quote at character " + std::to_string(pos + 1);
      ++pos;
      if (pos == line.size()) {
        fields_.emplace_back();
        return std::nullopt;
      }
      continue;
    }
    const std::size_t end = line.find(delimiter_, pos);
    if (end == std::string_view::npos) {
      fields_.push_back(line.substr(pos));
      return std::nullopt;
    }
    fields_.push_back(line.substr(pos, end - pos));
    pos = end + 1;
    if (pos == line.size()) {
      fields_.emplace_back();
      return std::nullopt;
    }
  }
}

std::string_view trim(std::string_view s) noexcept {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

std::optional<double> parse_number(std::string_view field) noexcept {
  field = trim(field);
  if (field.empty()) return std::nullopt;
  if (field.front() == '+') {  // from_chars rejects a leading plus; accept it, but only once
    field.remove_prefix(1);
    if (field.empty() || field.front() == '-' || field.front() == '+') return std::nullopt;
  }
  double value = 0.0;
  const char* first = field.data();
  const char* last = first + field.size();
  const auto [ptr, ec] = std::from_chars(first, last, value, std::chars_format::general);
  if (ec != std::errc{} || ptr != last) return std::nullopt;
  return value;
}

std::string quote_for_message(std::string_view field) {
  constexpr std::size_t limit = 40;
  std::string out = "'";
  if (field.size() > limit) {
    out.append(field.substr(0, limit));
    out += "...";
  } else {
    out.append(field);
  }
  out += "'";
  return out;
}

}  // namespace qprio::replay::text
