// Duration text as CI users write it for --time-budget: "90s", "10m", "1h", "1h30m", "1.5h", "45".
// Pure function; safe from any thread.
#pragma once

#include <optional>
#include <string_view>

namespace qprio::client {

// Seconds, or nullopt when the text is not a positive finite duration. A bare number is seconds.
std::optional<double> parse_duration_seconds(std::string_view text) noexcept;

}  // namespace qprio::client
