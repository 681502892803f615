#include "server/http/json_text.h"

#include <array>
#include <cstdio>
#include <cstring>
#include <nlohmann/json.hpp>

namespace qprio::server {

void append_json_string(std::string& out, std::string_view text) {
  // Bytes that are not copied as they are: '"', '\\', control bytes, and >= 0x80 (the whole text then
  // goes through nlohmann). One table lookup per byte keeps the common all-plain name a single pass.
  static constexpr auto kSpecial = [] {
    std::array<bool, 256> special{};
    for (int c = 0; c < 0x20; ++c) special[c] = true;
    for (int c = 0x80; c < 0x100; ++c) special[c] = true;
    special['"'] = special['\\'] = true;
    return special;
  }();
  const auto* bytes = reinterpret_cast<const unsigned char*>(text.data());
  std::size_t i = 0;
  for (std::uint64_t word; i + 8 <= text.size(); i += 8) {
    std::memcpy(&word, bytes + i, 8);
    if (!plain_json_word(word)) break;
  }
  while (i < text.size() && !kSpecial[bytes[i]]) ++i;
  if (i == text.size()) {
    out += '"';
    out.append(text.data(), text.size());
    out += '"';
    return;
  }
  for (std::size_t k = i; k < text.size(); ++k) {
    if (bytes[k] >= 0x80) {
      out += nlohmann::json(std::string(text)).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
      return;
    }
  }
  out += '"';
  std::size_t run = 0;  // start of the bytes not yet appended
  for (; i < text.size(); ++i) {
    const unsigned char c = bytes[i];
    if (!kSpecial[c]) continue;
    out.append(text.data() + run, i - run);
    run = i + 1;
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\b': out += "\\b"; break;
      case '\t': out += "\\t"; break;
      case '\n': out += "\\n"; break;
      case '\f': out += "\\f"; break;
      case '\r': out += "\\r"; break;
      default: {
        char escaped[7];
        std::snprintf(escaped, sizeof escaped, "\\u%04x", static_cast<unsigned>(c));
        out += escaped;
      }
    }
  }
  out.append(text.data() + run, text.size() - run);
  out += '"';
}

namespace {
template <class Texts>
void append_strings(std::string& out, const Texts& texts) {
  out += '[';
  for (std::size_t k = 0; k < texts.size(); ++k) {
    if (k > 0) out += ',';
    append_json_string(out, texts[k]);
  }
  out += ']';
}
}  // namespace

void append_json_strings(std::string& out, const std::vector<std::string>& texts) { append_strings(out, texts); }
void append_json_strings(std::string& out, const util::NameList& texts) { append_strings(out, texts); }

JsonText::JsonText(std::size_t reserve_bytes) { out_.reserve(reserve_bytes); }

void JsonText::before_value() {
  if (after_key_) {
    after_key_ = false;
    return;
  }
  if (!need_comma_.empty()) {
    if (need_comma_.back()) out_ += ',';
    need_comma_.back() = true;
  }
}

JsonText& JsonText::begin_object() {
  before_value();
  out_ += '{';
  need_comma_.push_back(false);
  return *this;
}

JsonText& JsonText::end_object() {
  out_ += '}';
  need_comma_.pop_back();
  return *this;
}

JsonText& JsonText::begin_array() {
  before_value();
  out_ += '[';
  need_comma_.push_back(false);
  return *this;
}

JsonText& JsonText::end_array() {
  out_ += ']';
  need_comma_.pop_back();
  return *this;
}

JsonText& JsonText::key(std::string_view name) {
  before_value();
  append_json_string(out_, name);
  out_ += ':';
  after_key_ = true;
  return *this;
}

JsonText& JsonText::value(std::string_view text) {
  before_value();
  append_json_string(out_, text);
  return *this;
}

JsonText& JsonText::value(std::uint64_t number) {
  before_value();
  out_ += std::to_string(number);
  return *this;
}

JsonText& JsonText::value(std::int64_t number) {
  before_value();
  out_ += std::to_string(number);
  return *this;
}

JsonText& JsonText::value(double number) {
  before_value();
  // nlohmann's own formatting (grisu2 shortest round trip), so the bytes match a dump of the tree.
  out_ += nlohmann::json(number).dump();
  return *this;
}

JsonText& JsonText::value(bool flag) {
  before_value();
  out_ += flag ? "true" : "false";
  return *this;
}

JsonText& JsonText::null() {
  before_value();
  out_ += "null";
  return *this;
}

JsonText& JsonText::raw(std::string_view json) {
  before_value();
  out_ += json;
  return *this;
}

}  // namespace qprio::server
