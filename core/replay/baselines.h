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

// The history rules (latest_failure, smith_rule, last_failure_first, shortest_first) live in
// core/tcp/history_rules.h beside the agent's prior that uses them.

}  // namespace qprio::replay
