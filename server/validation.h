// Input rules of the API (project names, test names, durations, verdicts, sizes) as pure checks that
// name the offending field. Pure functions; thread-safe.
#pragma once

#include <cstddef>
#include <string_view>

namespace qprio::server {

inline constexpr std::size_t kMaxTestNameBytes = 4096;
inline constexpr std::size_t kMaxResultsPerCycle = 1'000'000;
inline constexpr std::size_t kMaxCycleIdBytes = 256;
inline constexpr std::size_t kMaxFeatureNameBytes = 256;
inline constexpr std::size_t kMaxFeaturesPerResult = 256;

// ^[A-Za-z0-9][A-Za-z0-9._-]{0,127}$
bool valid_project_name(std::string_view name) noexcept;

// Well-formed UTF-8 (no overlongs, no surrogates, nothing above U+10FFFF).
bool valid_utf8(std::string_view text) noexcept;

// 1..4096 bytes of valid UTF-8.
bool valid_test_name(std::string_view name) noexcept;

// 1..256 bytes of valid UTF-8 without control characters.
bool valid_cycle_id(std::string_view id) noexcept;

// Throws ApiError 400 invalid_project when the name breaks the rule.
void require_project_name(std::string_view name);

}  // namespace qprio::server
