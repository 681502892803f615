// Query parameters as the API reads them: each given at most once, numbers as plain decimal text
// (from_chars: no blanks, no hex, no sign games), each refusal an ApiError 400 naming the parameter and
// quoting its text. Pure functions; thread-safe.
#pragma once

#include <httplib.h>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

namespace qprio::server {

// The one value of query parameter `key`, empty when absent; throws when it is given twice.
std::optional<std::string> query_param(const httplib::Params& params, const char* key);

// A decimal integer in min..max, named `field` in the refusal.
std::uint64_t parse_integer_text(const std::string& text, const std::string& field, std::uint64_t min, std::uint64_t max);
// A decimal number of seconds in 0..max.
double parse_seconds_text(const std::string& text, const std::string& field, double max);
// A decimal number in (0, 1].
double parse_share_text(const std::string& text, const std::string& field);

// The integer parameter `key` in min..max, `fallback` when absent.
std::size_t parse_count_param(const httplib::Params& params, const char* key, std::size_t fallback, std::size_t min,
                              std::size_t max);
// The same for a value already taken (query_param).
std::size_t parse_count_param(const std::string& text, const char* field, std::size_t min, std::size_t max);

}  // namespace qprio::server
