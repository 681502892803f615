// Subsets: how much of a ranked order a cycle runs. One home for the three ways a team asks for a
// subset (an absolute time budget, a share of the request's expected time, a confidence target) and
// for the arithmetic that checks them afterwards (what a share of a past cycle would have caught).
// A selection is filled knapsack-style in priority order: walk the order once and take every test whose
// expected seconds still fit what is left, so one long test does not block the short ones after it.
// Never empty when the order is not. Pure functions; thread-safe.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <vector>

#include "core/tcp/rank_objective.h"

namespace qprio::tcp {

// The confidence target is read from the project's last kDefaultConfidenceCycles failing cycles, and
// only once it has kMinConfidenceCycles of them (fewer say too little: everything is selected).
inline constexpr std::size_t kDefaultConfidenceCycles = 50;
inline constexpr std::size_t kMinConfidenceCycles = 10;

struct Selection {
  std::vector<std::size_t> positions;  // ascending positions in the order that run
  double expected_seconds = 0.0;       // their summed expected seconds
  bool forced_first = false;           // nothing fitted: the first runnable test was taken anyway
};

// `expected[k]` is the expected seconds of the order's k-th test (finite, >= 0). `runnable[k]` false
// marks a test known not to run (recorded only as skipped): it is never what the budget is spent on,
// and a forced first pick skips it (empty span: all runnable). A budget at or above the sum selects
// every position. Budgets compare with a relative slack of 1e-12 so a sum that equals the budget fits.
Selection fill_time_budget(std::span<const double> expected, double budget_seconds,
                           std::span<const bool> runnable = {});

// Every position (a full run, or no subset asked for).
Selection select_all(std::span<const double> expected);

// What an order is for when `share` of its expected time runs (none: everything, on purpose): a share below
// 1 cuts a subset from its front (RankObjective::first_failure); a share of 1, or none, runs it whole.
// The daemon and the subset replay both ask this (an absolute time budget always cuts one, unasked).
RankObjective objective_of_share(std::optional<double> share) noexcept;

// The share s of a cycle's expected test time that the next failing cycle's first failure falls within
// with probability at least `confidence`, when that cycle is like the past ones (exchangeable):
// `first_failure_shares[i]` is the share of past cycle i's test time spent up to and including its first
// failing test (in [0, 1]), in the order that cycle was given. The answer is the ceil((n + 1) * confidence)-th
// smallest of the n shares (the split-conformal quantile), the largest when n is too small for that: the
// plain ceil(n * confidence)-th covers a new cycle only with probability ceil(n * confidence) / (n + 1),
// 0.86 for a 90% target on 20 cycles, and measured so in replay (docs/agent.md, "Replaying subsets").
// Requires 0 < confidence <= 1 and a non-empty span; the answer is one of the given shares.
double share_for_confidence(std::span<const double> first_failure_shares, double confidence);

// The share of the given cycles whose first failure falls within `share` (a subset of that share of
// the expected time would have run a failing test). 0 for an empty span.
double caught_within(std::span<const double> first_failure_shares, double share) noexcept;

}  // namespace qprio::tcp
