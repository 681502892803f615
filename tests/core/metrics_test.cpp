// Each metric against cases computed by hand from the definitions in README.md / shared/METRICS.md.
#include "core/tcp/metrics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

namespace qprio::tcp {
namespace {

constexpr RankedOutcome F(double t = 0.0) { return {true, t}; }
constexpr RankedOutcome P(double t = 0.0) { return {false, t}; }

TEST(Apfd, UndefinedWithoutFailures) {
  const std::vector<RankedOutcome> none{P(1), P(2)};
  EXPECT_FALSE(apfd(none).has_value());
  EXPECT_FALSE(apfd(std::vector<RankedOutcome>{}).has_value());
}

TEST(Apfd, SingleFailingTestScoresOneHalf) {
  // 1 - 1/(1*1) + 1/2
  EXPECT_DOUBLE_EQ(*apfd(std::vector{F()}), 0.5);
}

TEST(Apfd, FailureFirstOfFour) {
  // 1 - 1/4 + 1/8
  EXPECT_DOUBLE_EQ(*apfd(std::vector{F(), P(), P(), P()}), 0.875);
}

TEST(Apfd, TwoFailuresAtPositionsTwoAndFour) {
  // 1 - (2+4)/(4*2) + 1/8
  EXPECT_DOUBLE_EQ(*apfd(std::vector{P(), F(), P(), F()}), 0.375);
}

TEST(Apfd, IgnoresDurations) {
  EXPECT_DOUBLE_EQ(*apfd(std::vector{P(100), F(1)}), *apfd(std::vector{P(0), F(0)}));
}

TEST(Apfdc, UndefinedWithoutFailures) { EXPECT_FALSE(apfdc(std::vector{P(3), P(1)}).has_value()); }

TEST(Apfdc, CheapFailureFirst) {
  // (4 - 1/2) / (4*1)
  EXPECT_DOUBLE_EQ(*apfdc(std::vector{F(1), P(3)}), 0.875);
}

TEST(Apfdc, CheapFailureLast) {
  // (1 - 1/2) / (4*1)
  EXPECT_DOUBLE_EQ(*apfdc(std::vector{P(3), F(1)}), 0.125);
}

TEST(Apfdc, TwoFailures) {
  // ((4 - 2/2) + (1 - 1/2)) / (4*2)
  EXPECT_DOUBLE_EQ(*apfdc(std::vector{F(2), P(1), F(1)}), 0.4375);
}

TEST(Apfdc, SingleTest) { EXPECT_DOUBLE_EQ(*apfdc(std::vector{F(5)}), 0.5); }

TEST(Apfdc, AllZeroDurationsFallBackToApfd) {
  const std::vector ranked{P(0), F(0), P(0)};
  // APFD = 1 - 2/3 + 1/6
  EXPECT_DOUBLE_EQ(*apfdc(ranked), 0.5);
  EXPECT_DOUBLE_EQ(*apfdc(ranked), *apfd(ranked));
}

TEST(Apfdc, EqualDurationsEqualApfd) {
  const std::vector ranked{P(2), F(2), P(2), F(2), P(2)};
  EXPECT_NEAR(*apfdc(ranked), *apfd(ranked), 1e-12);
}

TEST(Nrpa, UndefinedForEmptyCycle) { EXPECT_FALSE(nrpa(std::vector<RankedOutcome>{}).has_value()); }

TEST(Nrpa, SingleTestIsOptimal) {
  EXPECT_DOUBLE_EQ(*nrpa(std::vector{P(4)}), 1.0);
  EXPECT_DOUBLE_EQ(*nrpa(std::vector{F(4)}), 1.0);
}

TEST(Nrpa, OptimalOrderScoresOne) { EXPECT_DOUBLE_EQ(*nrpa(std::vector{F(1), P(1.5), P(2)}), 1.0); }

TEST(Nrpa, ReversedOrderWithoutTies) {
  // rank*: F1 -> 3, P1 -> 2, P2 -> 1. RPA = 1*3 + 2*2 + 3*1 = 10; normaliser 3*4*7/6 = 14.
  EXPECT_DOUBLE_EQ(*nrpa(std::vector{P(2), P(1), F(1)}), 10.0 / 14.0);
}

TEST(Nrpa, NoFailuresStillRanksByDuration) {
  // rank*: P1 -> 2, P5 -> 1. Reversed: RPA = 1*2 + 2*1 = 4; normaliser 5.
  EXPECT_DOUBLE_EQ(*nrpa(std::vector{P(5), P(1)}), 0.8);
}

TEST(Nrpa, TiedPassingTestsShareTheirMeanRank) {
  // Optimal: F (rank 3), then two equal P sharing (2+1)/2 = 1.5. Normaliser 3*3 + 1.5*2 + 1.5*1 = 13.5.
  // Failure last: RPA = 1.5*3 + 1.5*2 + 3*1 = 10.5.
  EXPECT_DOUBLE_EQ(*nrpa(std::vector{P(0), P(0), F(0)}), 10.5 / 13.5);
  EXPECT_DOUBLE_EQ(*nrpa(std::vector{F(0), P(0), P(0)}), 1.0);
}

TEST(Nrpa, TiedFailingTestsShareTheirMeanRank) {
  // Optimal: two equal F sharing 2.5, then P rank 1. Normaliser 2.5*3 + 2.5*2 + 1*1 = 13.5.
  EXPECT_DOUBLE_EQ(*nrpa(std::vector{P(0), F(1), F(1)}), (1.0 * 3 + 2.5 * 2 + 2.5 * 1) / 13.5);
}

TEST(Nrpa, AllTiedTestsScoreOneInEveryOrder) {
  EXPECT_DOUBLE_EQ(*nrpa(std::vector{P(0), P(0), P(0), P(0)}), 1.0);
}

TEST(Nrpa, EveryTieBreakOfTheOptimalOrderScoresExactlyOne) {
  // Many equal zero-duration classes, as in the Commons files: every permutation inside the tie groups is optimal.
  std::vector ranked{F(0), F(0), F(0.5), P(0), P(0), P(0), P(0.2), P(0.2)};
  std::vector<std::size_t> perm(ranked.size());
  for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = i;
  // Shuffle inside groups {0,1}, {3,4,5}, {6,7} only.
  for (int round = 0; round < 6; ++round) {
    std::next_permutation(perm.begin() + 3, perm.begin() + 6);
    if (round % 2) std::swap(perm[0], perm[1]);
    if (round % 3 == 0) std::swap(perm[6], perm[7]);
    std::vector<RankedOutcome> order;
    for (std::size_t i : perm) order.push_back(ranked[i]);
    EXPECT_EQ(*nrpa(order), 1.0);
  }
}

TEST(Nrpa, StaysInUnitIntervalAndBelowOneWhenOutOfOrder) {
  const std::vector ranked{P(3), P(0), F(2), P(1), F(0.5)};
  const double v = *nrpa(ranked);
  EXPECT_GT(v, 0.0);
  EXPECT_LT(v, 1.0);
}

TEST(Score, CombinesTheThreeMetrics) {
  const std::vector ranked{P(3), F(1)};
  const CycleScores s = score(ranked);
  EXPECT_DOUBLE_EQ(*s.apfd, *apfd(ranked));
  EXPECT_DOUBLE_EQ(*s.apfdc, *apfdc(ranked));
  EXPECT_DOUBLE_EQ(*s.nrpa, *nrpa(ranked));
  const CycleScores empty = score(std::vector<RankedOutcome>{});
  EXPECT_FALSE(empty.apfd || empty.apfdc || empty.nrpa);
}

TEST(MetricMeans, EmptyHasNoMeans) {
  MetricMeans means;
  EXPECT_EQ(means.cycles(), 0u);
  EXPECT_FALSE(means.apfd() || means.apfdc() || means.nrpa() || means.nrpa6());
}

TEST(MetricMeans, ApfdOverFailingCyclesNrpaOverAllNrpa6OverLargeCycles) {
  MetricMeans means;
  means.add(CycleScores{0.8, 0.6, 0.9}, 6);                   // counts everywhere
  means.add(CycleScores{std::nullopt, std::nullopt, 0.5}, 5);  // no failure, too small for nrpa6
  means.add(CycleScores{0.4, 0.2, 0.7}, 2);                   // too small for nrpa6
  means.add(CycleScores{std::nullopt, std::nullopt, 0.3}, 10);
  EXPECT_EQ(means.cycles(), 4u);
  EXPECT_DOUBLE_EQ(*means.apfd(), 0.6);
  EXPECT_DOUBLE_EQ(*means.apfdc(), 0.4);
  EXPECT_DOUBLE_EQ(*means.nrpa(), (0.9 + 0.5 + 0.7 + 0.3) / 4);
  EXPECT_DOUBLE_EQ(*means.nrpa6(), (0.9 + 0.3) / 2);
}

TEST(MetricMeans, CyclesWithoutFailuresLeaveApfdUndefined) {
  MetricMeans means;
  means.add(CycleScores{std::nullopt, std::nullopt, 1.0}, 3);
  EXPECT_FALSE(means.apfd().has_value());
  EXPECT_FALSE(means.apfdc().has_value());
  EXPECT_FALSE(means.nrpa6().has_value());
  EXPECT_DOUBLE_EQ(*means.nrpa(), 1.0);
}

// Time to the first failure, in seconds and as a share of the cycle's time (what a subset of a share
// catches); by count when the cycle took no time; empty without a failure.
TEST(FirstFailure, SecondsAndShareUpToAndIncludingTheFirstFailingTest) {
  const std::vector<RankedOutcome> ranked = {{false, 1.0}, {true, 3.0}, {true, 2.0}, {false, 4.0}};
  EXPECT_DOUBLE_EQ(*first_failure_seconds(ranked), 4.0);
  EXPECT_DOUBLE_EQ(*first_failure_share(ranked), 0.4);
  EXPECT_DOUBLE_EQ(*first_failure_share(std::vector<RankedOutcome>{{true, 5.0}}), 1.0);
  EXPECT_DOUBLE_EQ(*first_failure_share(std::vector<RankedOutcome>{{false, 0.0}, {true, 0.0}, {false, 0.0}, {false, 0.0}}), 0.5);
}

TEST(FirstFailure, UndefinedWithoutFailures) {
  EXPECT_FALSE(first_failure_seconds(std::vector<RankedOutcome>{{false, 1.0}}).has_value());
  EXPECT_FALSE(first_failure_share(std::vector<RankedOutcome>{{false, 1.0}}).has_value());
  EXPECT_FALSE(first_failure_share(std::vector<RankedOutcome>{}).has_value());
}

}  // namespace
}  // namespace qprio::tcp
