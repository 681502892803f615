// Subsets: the knapsack fill (short tests after a long one still fit, never empty, skipped-only tests
// never bought), the share a confidence target needs, and what a share would have caught.
#include <gtest/gtest.h>

#include <vector>

#include "core/tcp/subset.h"

namespace qprio::tcp {
namespace {

TEST(FillTimeBudget, ShortTestsAfterALongOneStillFit) {
  const std::vector<double> expected = {2.0, 10.0, 1.0, 1.0, 5.0};
  const Selection s = fill_time_budget(expected, 4.0);
  EXPECT_EQ(s.positions, (std::vector<std::size_t>{0, 2, 3}));
  EXPECT_DOUBLE_EQ(s.expected_seconds, 4.0);
  EXPECT_FALSE(s.forced_first);
}

TEST(FillTimeBudget, ABudgetBelowEveryTestTakesTheFirstRunnableOne) {
  const std::vector<double> expected = {0.0, 3.0, 2.0};
  const bool runnable[] = {false, true, true};
  const Selection s = fill_time_budget(expected, 1.0, runnable);
  ASSERT_EQ(s.positions.size(), 1u);
  EXPECT_EQ(s.positions[0], 1u);
  EXPECT_TRUE(s.forced_first);
}

TEST(FillTimeBudget, ASkippedOnlyTestIsNeverBoughtEvenWhenFree) {
  const std::vector<double> expected = {0.0, 1.0, 1.0};
  const bool runnable[] = {false, true, true};
  const Selection s = fill_time_budget(expected, 1.0, runnable);
  EXPECT_EQ(s.positions, (std::vector<std::size_t>{1}));
  EXPECT_FALSE(s.forced_first);
}

TEST(FillTimeBudget, ASumEqualToTheBudgetFitsAndAnEmptyOrderSelectsNothing) {
  const std::vector<double> expected = {0.1, 0.2, 0.3};
  EXPECT_EQ(fill_time_budget(expected, 0.6).positions.size(), 3u);
  EXPECT_TRUE(fill_time_budget({}, 5.0).positions.empty());
  EXPECT_EQ(select_all(expected).positions, (std::vector<std::size_t>{0, 1, 2}));
  EXPECT_NEAR(select_all(expected).expected_seconds, 0.6, 1e-12);
}

TEST(ShareForConfidence, TheSmallestShareThatCatchesTheTargetShareOfCycles) {
  const std::vector<double> shares = {0.5, 0.1, 0.2, 0.9, 0.3, 0.15, 0.05, 0.4, 0.25, 0.35};
  EXPECT_DOUBLE_EQ(share_for_confidence(shares, 0.9), 0.5);  // 9 of 10 within 0.5
  EXPECT_DOUBLE_EQ(share_for_confidence(shares, 1.0), 0.9);
  EXPECT_DOUBLE_EQ(share_for_confidence(shares, 0.5), 0.25);
  EXPECT_DOUBLE_EQ(share_for_confidence(shares, 0.01), 0.05);
  for (double c : {0.1, 0.35, 0.8, 0.9, 0.95}) EXPECT_GE(caught_within(shares, share_for_confidence(shares, c)), c);
}

TEST(CaughtWithin, CountsCyclesWhoseFirstFailureFallsInside) {
  const std::vector<double> shares = {0.2, 0.4, 1.0, 0.6};
  EXPECT_DOUBLE_EQ(caught_within(shares, 0.4), 0.5);
  EXPECT_DOUBLE_EQ(caught_within(shares, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(caught_within(shares, 0.1), 0.0);
  EXPECT_DOUBLE_EQ(caught_within({}, 0.5), 0.0);
}

}  // namespace
}  // namespace qprio::tcp
