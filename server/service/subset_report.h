// The arithmetic of subsets over past cycles: what a subset of a given share of a cycle's test time
// would have caught in each of the project's failing evaluated cycles (GET .../subsets), and the
// first-failure shares a confidence target is chosen from. Pure functions; thread-safe.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "server/store/records.h"

namespace qprio::server {

struct SubsetFigures {
  std::optional<double> share;  // empty: a confidence target without enough cycles (then all are empty)
  // The share of the cycles whose first failure fell within the subset, and of all their failures.
  std::optional<double> failing_cycles_caught, failures_caught;
  // Median over the cycles of the seconds to the first failure found within the subset, a missed cycle
  // counting as never found: empty when more than half are missed (with exactly half of an even count,
  // the lower middle value).
  std::optional<double> median_first_failure_seconds;
  std::optional<double> time_saved;     // 1 - share
  std::optional<double> seconds_saved;  // mean over the cycles of (1 - share) x the cycle's test seconds
};

// The first element of each cycle's detection points (cycles without any are skipped).
std::vector<double> first_failure_shares(std::span<const store::SubsetCycle> cycles);

// The figures of a subset of `share` of each cycle's test time (a share of the first failure equal to
// it counts as caught, with tcp::caught_within's slack). Without cycles only time_saved is set.
SubsetFigures subset_figures(std::span<const store::SubsetCycle> cycles, double share);

// Why a confidence target over `cycles` failing cycles selects everything (fewer than
// tcp::kMinConfidenceCycles), e.g. "7 failing cycles evaluated; a confidence target needs 10".
std::string too_few_cycles_reason(std::size_t cycles);

}  // namespace qprio::server
