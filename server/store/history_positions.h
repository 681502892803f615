// history_result_positions: which result of a NewCycle each of its histories belongs to, the join both
// backends' commits need to write a history row beside its test's result; and the other way round, the
// results without a history in the cycle. Pure functions; safe from any thread.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "server/store/records.h"

namespace qprio::store {

// A history with no result of the same test in the cycle.
inline constexpr std::size_t kNoResult = static_cast<std::size_t>(-1);

// For each history k, the index of the result naming the same test, or kNoResult. The daemon sends the
// histories in the results' order, so the k-th of each names the same test and no map is built; any
// other order goes through one map of the results' positions.
std::vector<std::size_t> history_result_positions(const NewCycle& cycle);

// The indexes of the results no history names (given `history_results`, history_result_positions'
// answer), in order: a commit marks only these tests' rows seen, the others' history rows carry it.
std::vector<std::size_t> results_without_history(const NewCycle& cycle, std::span<const std::size_t> history_results);

}  // namespace qprio::store
