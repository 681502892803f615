// What is wrong with JSON text, and where: the diagnosis behind JsonReader's invalid_json messages,
// run only once simdjson has refused a body (it says what kind of fault, not always where). Pure
// functions; thread-safe.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "server/http/json_depth.h"

namespace qprio::server {

// A fault at a 0-based offset of the text (text.size(): the text ends too early), and what it is.
struct SyntaxFault {
  std::size_t offset = 0;
  std::string reason;
};

bool json_space(char c) noexcept;
// Where the token of a number or literal that starts at `at` ends: the next blank or structural byte, or
// the end of the text.
std::size_t scalar_token_end(std::string_view text, std::size_t at) noexcept;
// Whether a whole token is a number of JSON's grammar ("-0.5e3"; not "01", "1.", "4-").
bool is_json_number(std::string_view token) noexcept;
// "nested deeper than 32 levels".
std::string depth_reason();
// What is wrong with the value that starts at `at` and could not be read: a number ("invalid number
// '01'", "number overflow parsing '1e999'"), a literal, a string (a bad escape or a lone surrogate), or
// a byte that starts no value.
std::string value_fault(std::string_view text, std::size_t at);
// A raw control byte inside a string, or a string that never closes; empty when neither.
std::optional<SyntaxFault> string_fault(std::string_view text);
// The first byte that is not UTF-8, naming the member that holds it ("invalid UTF-8 in
// changed_files[3]", "... in a member name of results[2]") when the text reads that far with the
// invalid bytes replaced.
SyntaxFault invalid_utf8_fault(std::string_view text);
// Where the brackets stop pairing up: a closer that does not match, one bracket beyond the depth limit,
// text after the top-level value, or (at text.size()) an end before the value closes.
SyntaxFault bracket_fault(std::string_view text);

}  // namespace qprio::server
