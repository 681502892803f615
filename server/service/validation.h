// Input rules of the API (project names, test names, durations, verdicts, sizes) as pure checks and the
// bounds they check against. Pure functions; thread-safe.
#pragma once

#include <cstddef>
#include <string_view>

namespace qprio::server {

inline constexpr std::size_t kMaxTestNameBytes = 4096;
inline constexpr std::size_t kMaxResultsPerCycle = 1'000'000;
inline constexpr std::size_t kMaxCycleIdBytes = 256;
inline constexpr std::size_t kMaxFeatureNameBytes = 256;
inline constexpr std::size_t kMaxFeaturesPerResult = 256;
// changed_files of a prioritize call or a cycle, and a result's file: repository-relative paths.
inline constexpr std::size_t kMaxChangedFiles = 100'000;
inline constexpr std::size_t kMaxFilePathBytes = 4096;
inline constexpr std::size_t kMaxRevisionBytes = 256;
// Names one prioritize call may list.
inline constexpr std::size_t kMaxPrioritizeTests = 1'000'000;
// Longest accepted duration of one result (about 116 days). With at most kMaxResultsPerCycle results a
// cycle's time sums to at most 1e13 s, so every sum, APFDc, NRPA and mean the daemon computes is finite
// for every accepted input (1e308 s, a finite double, used to overflow the sum to infinity).
inline constexpr double kMaxDurationSeconds = 1e7;
// Largest accepted time budget: more than any cycle can hold (kMaxResultsPerCycle x kMaxDurationSeconds).
inline constexpr double kMaxTimeBudgetSeconds = 1e13;

// ^[A-Za-z0-9][A-Za-z0-9._-]{0,127}$
bool valid_project_name(std::string_view name) noexcept;

// Well-formed UTF-8 (no overlongs, no surrogates, nothing above U+10FFFF).
bool valid_utf8(std::string_view text) noexcept;
// The length of the longest well-formed prefix of `text` (text.size() when all of it is).
std::size_t utf8_valid_prefix(std::string_view text) noexcept;

// 1..4096 bytes of valid UTF-8.
bool valid_test_name(std::string_view name) noexcept;

// A repository-relative file path (changed_files, a result's file): 1..4096 bytes of valid UTF-8.
bool valid_file_path(std::string_view path) noexcept;

// 1..256 bytes of valid UTF-8 without control characters.
bool valid_cycle_id(std::string_view id) noexcept;

// Throws ServiceError invalid_project when the name breaks the rule.
void require_project_name(std::string_view name);

}  // namespace qprio::server
