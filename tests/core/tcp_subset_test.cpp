// Subsets: the knapsack fill (short tests after a long one still fit, never empty, skipped-only tests
// never bought), the share a confidence target needs, and what a share would have caught.
#include <gtest/gtest.h>

#include <random>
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

TEST(ShareForConfidence, TheConformalQuantileOfThePastShares) {
  const std::vector<double> shares = {0.5, 0.1, 0.2, 0.9, 0.3, 0.15, 0.05, 0.4, 0.25, 0.35};
  EXPECT_DOUBLE_EQ(share_for_confidence(shares, 0.9), 0.9);   // ceil(11 * 0.9) = 10th of 10
  EXPECT_DOUBLE_EQ(share_for_confidence(shares, 0.8), 0.5);   // ceil(8.8) = 9th
  EXPECT_DOUBLE_EQ(share_for_confidence(shares, 1.0), 0.9);   // 11th: the largest there is
  EXPECT_DOUBLE_EQ(share_for_confidence(shares, 0.5), 0.3);   // ceil(5.5) = 6th
  EXPECT_DOUBLE_EQ(share_for_confidence(shares, 0.01), 0.05);
  for (double c : {0.1, 0.35, 0.8, 0.9, 0.95}) EXPECT_GE(caught_within(shares, share_for_confidence(shares, c)), c);
}

TEST(ShareForConfidence, FiftyCyclesAtNinetyPercentTakeTheFortySixthShare) {
  std::vector<double> shares;
  for (int i = 50; i >= 1; --i) shares.push_back(i / 50.0);
  EXPECT_DOUBLE_EQ(share_for_confidence(shares, 0.9), 46 / 50.0);  // ceil(51 * 0.9) = 46; the plain rule took 45
}

// The promise a team reads into "90%": a next cycle like the past ones is caught at least that often. The
// plain empirical quantile (the 18th of 20) keeps it only 18/21 = 0.857 of the time; the conformal one 19/21.
TEST(ShareForConfidence, ANextCycleLikeThePastOnesIsCaughtAtLeastAtTheTarget) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> share(0.0, 1.0);
  std::size_t caught = 0;
  constexpr std::size_t kTrials = 20000;
  std::vector<double> past(20);
  for (std::size_t t = 0; t < kTrials; ++t) {
    for (double& s : past) s = share(rng);
    caught += share(rng) <= share_for_confidence(past, 0.9) ? 1 : 0;
  }
  const double covered = static_cast<double>(caught) / kTrials;
  EXPECT_GE(covered, 0.895);  // 19/21 = 0.905 expected; sd 0.002 over 20,000 trials
  EXPECT_LE(covered, 0.915);  // and not the whole cycle every time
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
