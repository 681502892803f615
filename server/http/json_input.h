// Reading request bodies safely: a nesting-depth limit checked before the parser runs, parse errors
// reported with the parser's byte position, and JsonScanner, the forward reader of the bodies' fast path.
// The functions are pure and thread-safe; a JsonScanner belongs to one thread.
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace qprio::server {

// Deep enough for every qpriod body (at most 4 levels) with room for clients' extra fields.
inline constexpr std::size_t kMaxJsonDepth = 32;

// Byte offset (0-based) of the bracket that first exceeds max_depth, or nullopt. Brackets inside
// strings do not count. nlohmann's parser itself is iterative, but a 32 MiB body of '[' would still
// build tens of millions of nested values and recursive copies/dumps could overflow the stack.
std::optional<std::size_t> find_excess_depth(std::string_view text, std::size_t max_depth) noexcept;

// Depth check, then parse. Throws ApiError 400 "invalid_json" naming the byte position.
nlohmann::json parse_json_body(std::string_view body);

// A forward scanner over one JSON text, for the request bodies' fast path (api_requests): it reads values
// straight into typed fields without building a tree, accepts only text nlohmann's parser accepts and
// decodes it to the same values, and answers false / empty for anything it does not handle (\u escapes,
// a number sign, overflow, nesting beyond kMaxJsonDepth, a syntax error), leaving that body to
// parse_json_body and its exact messages. Not thread-safe (one scanner per body); the text must outlive it.
class JsonScanner {
 public:
  explicit JsonScanner(std::string_view text) noexcept : p_(text.data()), end_(text.data() + text.size()) {}

  // Skips JSON whitespace, then consumes `c` when it is next.
  bool consume(char c) noexcept;
  // Only whitespace is left.
  bool at_end() noexcept;
  // The text not read yet.
  std::string_view rest() const noexcept { return std::string_view(p_, static_cast<std::size_t>(end_ - p_)); }
  // A string without \u escapes or raw control bytes, in well-formed UTF-8, decoded into `out`.
  bool string(std::string& out);
  // The same string as a view: into the text when it has no escape (no copy), else into `scratch`, which
  // holds the decoded bytes (the view is valid until the text or `scratch` changes).
  bool string(std::string_view& out, std::string& scratch);
  // A non-negative number (no sign) as nlohmann reads it (strtod and from_chars both round correctly).
  std::optional<double> unsigned_number() noexcept;
  // true, false or null (empty for anything else).
  std::optional<nlohmann::json> literal() noexcept;
  // Skips one value of any kind, checked as nlohmann would check it; returns its text. `depth` is the
  // nesting depth of the value's container (1 for a member of the body's top-level object).
  std::optional<std::string_view> value(std::size_t depth);

 private:
  void skip_whitespace() noexcept;
  bool number_text() noexcept;  // JSON's number grammar (sign allowed), finite as a double

  const char* p_;
  const char* end_;
  std::string scratch_;  // strings skipped by value()
};

}  // namespace qprio::server
