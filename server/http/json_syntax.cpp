#include "server/http/json_syntax.h"

#include <algorithm>
#include <cstdio>
#include <cstring>

#include "server/http/json_reader.h"
#include "server/http/json_string_state.h"
#include "server/service/validation.h"

namespace qprio::server {

namespace {

// The token starting at `at` as a message quotes it: at most 40 bytes of it.
std::string token_at(std::string_view text, std::size_t at) {
  return std::string(text.substr(at, std::min<std::size_t>(scalar_token_end(text, at) - at, 40)));
}


// The member holding the invalid UTF-8 at `target`: its path ("changed_files[3]", "results[2].test") or
// "a member name of PATH"; found by reading a copy whose invalid bytes are replaced. Empty when that
// copy does not read as far (a syntax error before it).
class Utf8Locator {
 public:
  Utf8Locator(std::string_view text, std::size_t target) : copy_(text), target_(target) {
    char* bytes = copy_.data();
    for (std::size_t at = 0; at < copy_.size();) {
      at += utf8_valid_prefix(std::string_view(bytes + at, copy_.size() - at));
      if (at < copy_.size()) bytes[at++] = '?';
    }
  }
  std::string member() {
    ondemand::document document;
    if (parser_.iterate(copy_).get(document) != simdjson::SUCCESS) return {};
    ondemand::json_type type;
    if (document.type().get(type) != simdjson::SUCCESS) return {};
    if (type == ondemand::json_type::string) return "the body";  // the text is that string
    ondemand::value root;
    if (document.get_value().get(root) != simdjson::SUCCESS) return {};
    std::string path;
    return walk(root, path, 1) ? found_ : std::string();
  }

 private:
  std::size_t offset(const char* at) const noexcept { return static_cast<std::size_t>(at - copy_.data()); }
  bool holds(std::string_view token) const noexcept {
    return target_ >= offset(token.data()) && target_ < offset(token.data()) + token.size();
  }
  // True once found; false on any error (the search then gives up).
  bool walk(ondemand::value& value, std::string& path, std::size_t depth) {
    ondemand::json_type type;
    if (value.type().get(type) != simdjson::SUCCESS || depth > kMaxJsonDepth) return false;
    if (type == ondemand::json_type::object) return walk_object(value, path, depth);
    if (type == ondemand::json_type::array) return walk_array(value, path, depth);
    if (type == ondemand::json_type::string && holds(value.raw_json_token())) {
      found_ = path.empty() ? std::string("the body") : path;
      return true;
    }
    consume_scalar(value, type);  // the iteration checks what follows a value once it is consumed
    return false;
  }
  // Whether the scalar read (the caller gives up either way: its search found nothing here).
  static bool consume_scalar(ondemand::value& value, ondemand::json_type type) {
    if (type == ondemand::json_type::string) {
      ondemand::raw_json_string raw;
      return value.get_raw_json_string().get(raw) == simdjson::SUCCESS;
    }
    if (type == ondemand::json_type::number) {
      double number = 0.0;
      return value.get_double().get(number) == simdjson::SUCCESS;
    }
    bool flag = false;
    if (type == ondemand::json_type::boolean) return value.get_bool().get(flag) == simdjson::SUCCESS;
    return value.is_null().get(flag) == simdjson::SUCCESS;
  }
  bool walk_object(ondemand::value& value, std::string& path, std::size_t depth) {
    ondemand::object object;
    if (value.get_object().get(object) != simdjson::SUCCESS) return false;
    for (auto result : object) {
      ondemand::field field;
      if (std::move(result).get(field) != simdjson::SUCCESS) return false;
      const char* key_start = field.key().raw() - 1;  // its opening quote
      std::string_view key;
      if (field.unescaped_key().get(key) != simdjson::SUCCESS) return false;
      ondemand::value& member = field.value();
      if (target_ >= offset(key_start) && target_ < offset(member.raw_json_token().data())) {
        found_ = "a member name of " + (path.empty() ? std::string("the body") : path);
        return true;
      }
      const std::size_t length = path.size();
      path.append(path.empty() ? "" : ".").append(key);
      if (walk(member, path, depth + 1)) return true;
      path.resize(length);
    }
    return false;
  }
  bool walk_array(ondemand::value& value, std::string& path, std::size_t depth) {
    ondemand::array array;
    if (value.get_array().get(array) != simdjson::SUCCESS) return false;
    std::size_t index = 0;
    for (auto element : array) {
      ondemand::value item;
      if (element.get(item) != simdjson::SUCCESS) return false;
      const std::size_t length = path.size();
      path.append("[").append(std::to_string(index++)).append("]");
      if (walk(item, path, depth + 1)) return true;
      path.resize(length);
    }
    return false;
  }

  simdjson::padded_string copy_;
  std::size_t target_;
  ondemand::parser parser_;
  std::string found_;
};

}  // namespace

bool json_space(char c) noexcept { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

std::size_t scalar_token_end(std::string_view text, std::size_t at) noexcept {
  std::size_t end = at;
  while (end < text.size() && !json_space(text[end]) && std::strchr(",:[]{}", text[end]) == nullptr) ++end;
  return end;
}

bool is_json_number(std::string_view t) noexcept {
  std::size_t i = 0;
  const auto digits = [&] {
    const std::size_t from = i;
    while (i < t.size() && t[i] >= '0' && t[i] <= '9') ++i;
    return i > from;
  };
  if (i < t.size() && t[i] == '-') ++i;
  if (i < t.size() && t[i] == '0') {
    ++i;
  } else if (!digits()) {
    return false;
  }
  if (i < t.size() && t[i] == '.' && (++i, !digits())) return false;
  if (i < t.size() && (t[i] == 'e' || t[i] == 'E')) {
    ++i;
    if (i < t.size() && (t[i] == '+' || t[i] == '-')) ++i;
    if (!digits()) return false;
  }
  return i == t.size();
}

std::string depth_reason() { return "nested deeper than " + std::to_string(kMaxJsonDepth) + " levels"; }

// What is wrong with the value starting at `at`, which simdjson could not read.
std::string value_fault(std::string_view text, std::size_t at) {
  if (at >= text.size()) return "unexpected end of input";
  const char c = text[at];
  const std::string token = token_at(text, at);
  if (c == '-' || (c >= '0' && c <= '9')) {
    // A number of the grammar that does not read is out of a double's range ("1e999").
    return is_json_number(token) ? "number overflow parsing '" + token + "'" : "invalid number '" + token + "'";
  }
  if (c == 't' || c == 'f' || c == 'n') return "invalid literal '" + token + "'";
  if (c == '"') return "invalid string: a bad escape or a lone surrogate";
  if (static_cast<unsigned char>(c) >= 0x20 && static_cast<unsigned char>(c) < 0x7f) {
    return std::string("unexpected '").append(1, c).append("'");
  }
  char byte[8];
  std::snprintf(byte, sizeof byte, "0x%02x", static_cast<unsigned>(static_cast<unsigned char>(c)));
  return std::string("unexpected byte ").append(byte);
}

std::optional<SyntaxFault> string_fault(std::string_view text) {
  bool in_string = false, escaped = false;
  std::size_t opened = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (!in_string) {
      if (c == '"') {
        in_string = true;
        opened = i;
      }
      continue;
    }
    if (c < 0x20) return SyntaxFault{i, "raw control byte in a string (it must be escaped)"};
    if (escaped) {
      escaped = false;
    } else if (c == '\\') {
      escaped = true;
    } else if (c == '"') {
      in_string = false;
    }
  }
  if (in_string) return SyntaxFault{opened, "unterminated string"};
  return std::nullopt;
}

SyntaxFault invalid_utf8_fault(std::string_view text) {
  const std::size_t at = utf8_valid_prefix(text);
  const std::string member = Utf8Locator(text, at).member();
  return {at, member.empty() ? std::string("invalid UTF-8") : "invalid UTF-8 in " + member};
}

SyntaxFault bracket_fault(std::string_view text) {
  std::string open;
  JsonStringState strings;
  bool closed = false;  // the top-level value has ended (never inside a string: none can open after it)
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (closed) {
      if (!json_space(c)) return {i, "unexpected trailing content"};
    } else if (strings.inside(c)) {
      continue;
    } else if (c == '{' || c == '[') {
      if (open.size() == kMaxJsonDepth) return {i, depth_reason()};
      open.push_back(c == '{' ? '}' : ']');
    } else if (c == '}' || c == ']') {
      if (open.empty() || open.back() != c) return {i, std::string("unexpected '").append(1, c).append("'")};
      open.pop_back();
      closed = open.empty();
    }
  }
  return {text.size(), "unexpected end of input"};
}

}  // namespace qprio::server
