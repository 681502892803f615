// history_result_positions: which result of a NewCycle each of its histories belongs to, the join both
// backends' commits need to write a history row beside its test's result. Pure function; safe from any
// thread.
#pragma once

#include <cstddef>
#include <vector>

#include "server/store/records.h"

namespace qprio::store {

// A history with no result of the same test in the cycle.
inline constexpr std::size_t kNoResult = static_cast<std::size_t>(-1);

// For each history k, the index of the result naming the same test, or kNoResult. The daemon sends the
// histories in the results' order, so the k-th of each names the same test and no map is built; any
// other order goes through one map of the results' positions.
std::vector<std::size_t> history_result_positions(const NewCycle& cycle);

}  // namespace qprio::store
