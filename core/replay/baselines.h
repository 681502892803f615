// Baselines: the reference orders (optimal, random, last failure first, shortest first), each a permutation.
// The `latest_failure` and `smith_rule` baselines live in core/tcp/history_rules.h, shared with the agent.
// Pure functions of their arguments (random_order advances its Rng); thread-safe for distinct arguments.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "core/rl/rng.h"
#include "core/tcp/metrics.h"
#include "core/tcp/prioritizer.h"

namespace qprio::replay {

// Failing tests first, then shorter first, by this cycle's own verdicts and durations (the oracle).
// Its ties keep the input order: no metric can tell them apart.
std::vector<std::size_t> optimal_order(std::span<const tcp::RankedOutcome> outcomes);

// A uniformly random permutation (Fisher-Yates).
std::vector<std::size_t> random_order(std::size_t n, rl::Rng& rng);

// The history-only rules read the Prioritizer's histories as they stand before the cycle is learned.
// A test without history counts as one that never failed and whose duration is 0: it comes after
// every test that failed in its last 10 runs, and otherwise ahead of every known test that took time
// (new tests are run early, the usual CI habit, and no duration is invented for them). Remaining ties
// break by test name (byte order), so the score never depends on the file's row order.

// Last verdict failed first, then more failures in the last 10 runs, then shorter expected duration.
std::vector<std::size_t> last_failure_first_order(std::span<const std::string> tests, const tcp::Prioritizer& p);

// Shorter expected duration first.
std::vector<std::size_t> shortest_first_order(std::span<const std::string> tests, const tcp::Prioritizer& p);

}  // namespace qprio::replay
