// history_result_positions: the join of a NewCycle's histories to its results that both backends' commits
// write by, in the daemon's order (no map) and in any other.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "server/store/history_positions.h"

namespace qprio::store {
namespace {

NewCycle cycle_of(const std::vector<std::string>& results, const std::vector<std::string>& histories) {
  NewCycle cycle;
  for (const std::string& name : results) {
    ResultRecord& result = cycle.results.emplace_back();
    result.test = name;
  }
  for (const std::string& name : histories) {
    TestHistoryRecord& history = cycle.histories.emplace_back();
    history.test = name;
  }
  return cycle;
}

TEST(HistoryResultPositions, HistoriesInTheResultsOrderPairUpByIndex) {
  EXPECT_EQ(history_result_positions(cycle_of({"a", "b", "c"}, {"a", "b", "c"})), (std::vector<std::size_t>{0, 1, 2}));
}

TEST(HistoryResultPositions, HistoriesInAnotherOrderAreFoundByName) {
  EXPECT_EQ(history_result_positions(cycle_of({"a", "b", "c"}, {"c", "a", "b"})), (std::vector<std::size_t>{2, 0, 1}));
  // In order up to a point, then not: the map serves the rest.
  EXPECT_EQ(history_result_positions(cycle_of({"a", "b", "c"}, {"a", "c", "b"})), (std::vector<std::size_t>{0, 2, 1}));
}

TEST(HistoryResultPositions, AHistoryWithoutAResultHasNone) {
  EXPECT_EQ(history_result_positions(cycle_of({"a"}, {"a", "x"})), (std::vector<std::size_t>{0, kNoResult}));
  EXPECT_EQ(history_result_positions(cycle_of({}, {"x"})), (std::vector<std::size_t>{kNoResult}));
  EXPECT_TRUE(history_result_positions(cycle_of({"a"}, {})).empty());
}

}  // namespace
}  // namespace qprio::store
