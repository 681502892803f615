// Duration text as CI users write it for --time-budget: "90s", "10m", "1h", "1h30m", "1.5h", "500ms",
// "45" and "0" (bare seconds). Pure function; safe from any thread.
#pragma once

#include <optional>
#include <string_view>

namespace qprio::client {

// Seconds (>= 0), or nullopt when the text is not a finite non-negative duration. Units h, m, s, ms,
// largest first, each at most once; a bare number is seconds and stands alone.
std::optional<double> parse_duration_seconds(std::string_view text) noexcept;

}  // namespace qprio::client
