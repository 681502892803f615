// JsonText: JSON written straight into one string, for answers too large to build as a json tree first
// (tens of thousands of nodes, each a map and string copies). The bytes equal nlohmann's dump() of the
// same values when the caller writes object members in byte order of their names, as nlohmann's
// std::map objects hold them (tests/server/server_json_text_test.cpp compares the two).
// Not thread-safe: one writer per answer.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/util/name_list.h"

namespace qprio::server {

// Whether none of the 8 bytes packed in `word` is one a JSON string writes specially: a control byte
// (< 0x20), '"', '\\' or a byte >= 0x80. Lets the answers' escaper step over plain names 8 bytes at a
// time. With no high bit set, "some byte is below n" is exactly ((x - n * ones) & ~x & highs) != 0.
constexpr bool plain_json_word(std::uint64_t word) noexcept {
  constexpr std::uint64_t ones = 0x0101010101010101ULL, highs = 0x8080808080808080ULL;
  if (word & highs) return false;
  const auto below = [](std::uint64_t x, std::uint64_t n) { return ((x - n * ones) & ~x & highs) != 0; };
  return !below(word, 0x20) && !below(word ^ ('"' * ones), 1) && !below(word ^ ('\\' * ones), 1);
}

// Appends `text` as a JSON string, byte for byte as nlohmann's dump(-1, ' ', false, replace) writes it:
// printable ASCII as is, '"' and '\\' escaped, control bytes as \b \t \n \f \r or \u00xx (lower-case hex).
// Text with any byte >= 0x80 goes through nlohmann itself (it validates UTF-8 and replaces what is not).
void append_json_string(std::string& out, std::string_view text);
// A JSON array of strings.
void append_json_strings(std::string& out, const std::vector<std::string>& texts);
void append_json_strings(std::string& out, const util::NameList& texts);

class JsonText {
 public:
  explicit JsonText(std::size_t reserve_bytes = 0);

  JsonText& begin_object();
  JsonText& end_object();
  JsonText& begin_array();
  JsonText& end_array();
  // The name of the next object member; its value follows.
  JsonText& key(std::string_view name);

  JsonText& value(std::string_view text);
  JsonText& value(const char* text) { return value(std::string_view(text)); }
  JsonText& value(const std::string& text) { return value(std::string_view(text)); }
  JsonText& value(std::uint64_t number);
  JsonText& value(std::uint32_t number) { return value(static_cast<std::uint64_t>(number)); }
  JsonText& value(std::int64_t number);
  // Formatted as nlohmann formats it (shortest round trip, ".0" on integral values); not finite: null.
  JsonText& value(double number);
  JsonText& value(bool flag);
  JsonText& null();
  template <typename T>
  JsonText& value(const std::optional<T>& v) {
    return v ? value(*v) : null();
  }

  // Appends an already formatted JSON value (e.g. nlohmann's dump of a small tree).
  JsonText& raw(std::string_view json);

  const std::string& text() const noexcept { return out_; }
  std::string take() && { return std::move(out_); }

 private:
  void before_value();

  std::string out_;
  // Per open container: whether the next element needs a comma. A key writes its own comma and leaves
  // the value to follow without one.
  std::vector<bool> need_comma_;
  bool after_key_ = false;
};

}  // namespace qprio::server
