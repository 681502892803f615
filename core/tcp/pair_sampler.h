// sample_pairs: which ordered pairs of a cycle the agent trains on, within a fixed budget.
// Pure given its Rng; thread-safe when each caller owns its Rng.
#pragma once

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "core/rl/rng.h"

namespace qprio::tcp {

using TestPair = std::pair<std::uint32_t, std::uint32_t>;

// Every pair (i < j) while n(n-1)/2 <= max_pairs. Beyond, a seeded sample: each failing test with up to
// `partners` random passing tests (the pairs that teach failure order), then random pairs up to max_pairs.
// Writes into `out` (cleared first) so a caller can reuse its buffer.
void sample_pairs(std::span<const std::uint8_t> failed, std::uint32_t max_pairs, std::uint32_t partners, rl::Rng& rng,
                  std::vector<TestPair>& out);

}  // namespace qprio::tcp
