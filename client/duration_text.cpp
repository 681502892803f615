#include "client/duration_text.h"

#include <charconv>
#include <cmath>

namespace qprio::client {

std::optional<double> parse_duration_seconds(std::string_view text) noexcept {
  if (text.empty()) return std::nullopt;
  double total = 0.0;
  const char* p = text.data();
  const char* const end = text.data() + text.size();
  int last_unit_rank = 5;  // units must appear largest first: h, m, s, ms; a bare number only alone
  while (p < end) {
    double value = 0.0;
    const auto [next, ec] = std::from_chars(p, end, value, std::chars_format::fixed);
    if (ec != std::errc() || next == p || value < 0.0) return std::nullopt;
    p = next;
    double scale = 1.0;
    int rank = 0;
    std::size_t unit_length = 1;
    if (p == end) {
      if (last_unit_rank != 5) return std::nullopt;  // "1h30" is ambiguous
    } else if (*p == 'h') {
      scale = 3600.0;
      rank = 4;
    } else if (*p == 'm' && p + 1 < end && p[1] == 's') {
      scale = 0.001;
      rank = 1;
      unit_length = 2;
    } else if (*p == 'm') {
      scale = 60.0;
      rank = 3;
    } else if (*p == 's') {
      scale = 1.0;
      rank = 2;
    } else {
      return std::nullopt;
    }
    if (p != end) {
      if (rank >= last_unit_rank) return std::nullopt;
      last_unit_rank = rank;
      p += unit_length;
    } else {
      last_unit_rank = 0;
    }
    total += value * scale;
  }
  if (!std::isfinite(total) || total < 0.0) return std::nullopt;
  return total;
}

}  // namespace qprio::client
