// The history rules shared by the agent's prior, the replay baselines and the daemon: latest_failure's
// tie-breaks and Smith's rule's probability and eps.
#include "core/tcp/history_rules.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/tcp/prioritizer.h"

namespace qprio::tcp {
namespace {

MergedResult result(std::string test, bool failed, double duration) {
  MergedResult r;
  r.test = std::move(test);
  r.verdict = failed ? Verdict::failed : Verdict::passed;
  r.attempts = 1;
  r.duration = duration;
  return r;
}

TEST(HistoryRules, LatestFailureOrdersByRecencyThenDurationThenName) {
  RuleKey recent{1, 9.0, "z"}, older{3, 0.1, "a"}, never{RuleKey::kNeverFailed, 0.0, "a"};
  EXPECT_TRUE(latest_failure_before(recent, older));
  EXPECT_TRUE(latest_failure_before(older, never));
  EXPECT_FALSE(latest_failure_before(never, recent));
  RuleKey shorter{3, 0.05, "z"};
  EXPECT_TRUE(latest_failure_before(shorter, older));  // same recency: shorter first
  RuleKey twin{3, 0.1, "b"};
  EXPECT_TRUE(latest_failure_before(older, twin));  // same recency and duration: by name
  EXPECT_FALSE(latest_failure_before(twin, older));
  EXPECT_FALSE(latest_failure_before(older, older));  // strict
}

TEST(HistoryRules, NeverFailedAndUnknownTestsComeLast) {
  TestHistory passed;
  passed.observe(result("p", false, 1.0), 0);
  EXPECT_EQ(RuleKey::of(&passed, 1.0, "p").runs_since_failure, RuleKey::kNeverFailed);
  EXPECT_EQ(RuleKey::of(nullptr, 1.0, "n").runs_since_failure, RuleKey::kNeverFailed);
  TestHistory failed_long_ago;
  failed_long_ago.observe(result("f", true, 1.0), 0);
  for (std::uint64_t c = 1; c <= 40; ++c) failed_long_ago.observe(result("f", false, 1.0), c);
  const RuleKey old = RuleKey::of(&failed_long_ago, 100.0, "f");
  EXPECT_EQ(old.runs_since_failure, 41u);
  EXPECT_TRUE(latest_failure_before(old, RuleKey::of(&passed, 0.0, "a")));  // any failure beats none
}

TEST(HistoryRules, SmithProbabilityIsTheDecayedRateWithItsPrior) {
  EXPECT_DOUBLE_EQ(smith_probability(nullptr), 0.5);
  TestHistory h;
  h.observe(result("t", true, 1.0), 0);
  h.observe(result("t", false, 1.0), 1);
  // decayed failures 0.8, decayed runs 1.8.
  EXPECT_DOUBLE_EQ(smith_probability(&h), (0.8 + 0.5) / (1.8 + 1.0));
  EXPECT_DOUBLE_EQ(smith_score(0.5, 1.0, 0.01), 0.5 / 1.01);
}

TEST(HistoryRules, SmithEpsIsOnePercentOfTheMedianWithAFloor) {
  EXPECT_DOUBLE_EQ(smith_eps(2.0), 0.02);
  EXPECT_GT(smith_eps(0.0), 0.0);  // every known test took 0 s: the score stays finite
  Prioritizer p;
  p.learn(std::vector<MergedResult>{result("a", false, 1.0), result("b", false, 3.0), result("c", false, 10.0)});
  EXPECT_DOUBLE_EQ(p.median_expected_duration(), 3.0);
}

TEST(HistoryRules, OrdersReadThePrioritizersHistories) {
  Prioritizer p;
  p.learn(std::vector<MergedResult>{result("slow_fail", true, 5.0), result("quick", false, 0.01),
                                    result("b_mid", false, 1.0), result("a_mid", false, 1.0)});
  const std::vector<std::string> tests = {"quick", "a_mid", "slow_fail", "b_mid", "brand_new"};
  // latest_failure: the failure first however long; then by expected duration (the new test gets the
  // mean of the known ones, 1.7525 s), names breaking the a_mid/b_mid tie.
  EXPECT_EQ(latest_failure_order(tests, p), (std::vector<std::size_t>{2, 0, 1, 3, 4}));
  // Smith: the new test has p = 0.5, the failure 0.75 over 5 s; passing tests 0.25 over their durations.
  const auto smith = smith_rule_order(tests, p);
  EXPECT_EQ(smith.front(), 0u);  // 0.25 / 0.01 s beats everything
  // a_mid and b_mid score equal: name order.
  const auto pos = [&](std::size_t i) { return std::find(smith.begin(), smith.end(), i) - smith.begin(); };
  EXPECT_LT(pos(1), pos(3));
}

}  // namespace
}  // namespace qprio::tcp
