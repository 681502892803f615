#include "server/http/query_params.h"

#include <charconv>
#include <cmath>
#include <cstdio>

#include "server/http/api_error.h"

namespace qprio::server {

std::optional<std::string> query_param(const httplib::Params& params, const char* key) {
  const auto range = params.equal_range(key);
  if (range.first == range.second) return std::nullopt;
  if (std::next(range.first) != range.second) throw bad_request(std::string(key) + " may be given only once");
  return range.first->second;
}

std::uint64_t parse_integer_text(const std::string& text, const std::string& field, std::uint64_t min, std::uint64_t max) {
  std::uint64_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || value < min || value > max) {
    throw bad_request(field + " must be an integer in " + std::to_string(min) + ".." + std::to_string(max) + ", got '" +
                      text + "'");
  }
  return value;
}

namespace {

// A plain decimal number (from_chars), finite; empty when the text is anything else.
std::optional<double> decimal(const std::string& text) {
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value, std::chars_format::general);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) return std::nullopt;
  return value;
}

}  // namespace

double parse_seconds_text(const std::string& text, const std::string& field, double max) {
  const auto value = decimal(text);
  if (!value || *value < 0 || *value > max) {
    char bound[32];
    std::snprintf(bound, sizeof bound, "%g", max);
    throw bad_request(field + " must be a finite number of seconds in 0.." + bound + ", got '" + text + "'");
  }
  return *value;
}

double parse_share_text(const std::string& text, const std::string& field) {
  const auto value = decimal(text);
  if (!value || *value <= 0.0 || *value > 1.0) throw bad_request(field + " must be a number in (0, 1], got '" + text + "'");
  return *value;
}

std::size_t parse_count_param(const std::string& text, const char* field, std::size_t min, std::size_t max) {
  return static_cast<std::size_t>(parse_integer_text(text, field, min, max));
}

std::size_t parse_count_param(const httplib::Params& params, const char* key, std::size_t fallback, std::size_t min,
                              std::size_t max) {
  if (auto text = query_param(params, key)) return parse_count_param(*text, key, min, max);
  return fallback;
}

}  // namespace qprio::server
