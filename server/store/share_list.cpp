#include "server/store/share_list.h"

#include <charconv>
#include <cmath>
#include <string>

#include "server/store/store_error.h"

namespace qprio::store {

namespace {

[[noreturn]] void corrupt(std::string_view cycle, std::string_view text) {
  throw StoreError(StoreErrorKind::corrupt, "detection points of cycle '" + std::string(cycle) +
                                                "' are not a JSON array of numbers: '" +
                                                std::string(text.substr(0, 80)) + "'");
}

std::size_t skip_blanks(std::string_view text, std::size_t at) {
  while (at < text.size() && (text[at] == ' ' || text[at] == '\n' || text[at] == '\t' || text[at] == '\r')) ++at;
  return at;
}

}  // namespace

std::vector<double> parse_share_list(std::string_view text, std::string_view cycle) {
  std::vector<double> shares;
  std::size_t at = skip_blanks(text, 0);
  if (at >= text.size() || text[at] != '[') corrupt(cycle, text);
  at = skip_blanks(text, at + 1);
  if (at < text.size() && text[at] == ']') {
    if (skip_blanks(text, at + 1) != text.size()) corrupt(cycle, text);
    return shares;
  }
  while (true) {
    double value = 0.0;
    const auto [end, ec] = std::from_chars(text.data() + at, text.data() + text.size(), value);
    if (ec != std::errc() || !std::isfinite(value)) corrupt(cycle, text);
    shares.push_back(value);
    at = skip_blanks(text, static_cast<std::size_t>(end - text.data()));
    if (at >= text.size()) corrupt(cycle, text);
    if (text[at] == ']') break;
    if (text[at] != ',') corrupt(cycle, text);
    at = skip_blanks(text, at + 1);
  }
  if (skip_blanks(text, at + 1) != text.size()) corrupt(cycle, text);
  return shares;
}

}  // namespace qprio::store
