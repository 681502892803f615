// What an order is for decides the history rule its prior follows (core/tcp/rank_objective.h): a whole
// order follows the rule with the higher summed APFDc, an order a subset is cut from the rule that reached
// first failures sooner. Checked on the model's sums, on what training adds to them, and on a trained
// Prioritizer whose two comparisons disagree.
#include "core/tcp/rank_objective.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/tcp/agent_prior.h"
#include "core/tcp/pairwise_agent.h"
#include "core/tcp/prioritizer.h"
#include "core/tcp/result.h"
#include "tests/support/rate_history.h"

namespace qprio::tcp {
namespace {

AgentModel with_rule_sums(std::uint64_t cycles, double apfdc_diff, double first_failure_diff) {
  AgentModel m = AgentModel::fresh({});
  m.rule_cycles = cycles;
  m.rule_diff_sum = apfdc_diff;
  m.first_failure_diff_sum = first_failure_diff;
  return m;
}

TEST(RankObjective, EachObjectiveFollowsItsOwnRuleComparison) {
  const AgentModel apfdc_smith = with_rule_sums(5, 0.3, -0.3);
  EXPECT_TRUE(smith_first(apfdc_smith, RankObjective::all_failures));
  EXPECT_FALSE(smith_first(apfdc_smith, RankObjective::first_failure));
  EXPECT_TRUE(prior_rule(apfdc_smith, false).smith);  // a whole order unless told otherwise
  EXPECT_FALSE(prior_rule(apfdc_smith, false, RankObjective::first_failure).smith);
  const AgentModel first_smith = with_rule_sums(5, -0.3, 0.3);
  EXPECT_FALSE(smith_first(first_smith, RankObjective::all_failures));
  EXPECT_TRUE(smith_first(first_smith, RankObjective::first_failure));
}

TEST(RankObjective, TooFewCyclesATieOrNoRuleChoiceFollowLatestFailureForBoth) {
  for (const RankObjective objective : {RankObjective::all_failures, RankObjective::first_failure}) {
    EXPECT_FALSE(smith_first(with_rule_sums(2, 0.3, 0.3), objective));  // min_failing_cycles is 3
    EXPECT_FALSE(smith_first(with_rule_sums(5, 0.0, 0.0), objective));
    AgentModel off = with_rule_sums(5, 0.3, 0.3);
    off.config.choose_rule = false;
    EXPECT_FALSE(smith_first(off, objective));
  }
}

// One cycle of two tests where the rules disagree: latest_failure puts first the long test whose last run
// failed, Smith's rule the short one it expects to fail more often per second. Only the long one fails now:
// latest_failure's order reaches it after 9 of 10 seconds, Smith's after all 10.
TEST(RankObjective, TrainingAddsLatestFailuresFirstFailureShareMinusSmiths) {
  AgentModel m = AgentModel::fresh({});
  std::vector<TestView> views(2);
  views[0].rule.runs_since_failure = 1;
  views[0].rule.expected_duration = 9.0;
  views[0].rule.name = "long_failed_last_run";
  views[0].calibrated = 0.001;
  views[1].rule.runs_since_failure = RuleKey::kNeverFailed;
  views[1].rule.expected_duration = 1.0;
  views[1].rule.name = "short";
  views[1].calibrated = 0.5;
  for (TestView& v : views) {
    v.is_new = false;
    v.eps = 0.01;
    v.finish();
  }
  const std::vector<RankedOutcome> outcomes = {{true, 9.0}, {false, 1.0}};
  train_on_cycle(m, views, outcomes, 0);
  ASSERT_EQ(m.rule_cycles, 1u);
  EXPECT_DOUBLE_EQ(m.first_failure_diff_sum, 0.9 - 1.0);
  EXPECT_DOUBLE_EQ(m.rule_diff_sum, *apfdc(std::vector<RankedOutcome>{{false, 1.0}, {true, 9.0}}) -
                                        *apfdc(std::vector<RankedOutcome>{{true, 9.0}, {false, 1.0}}));
  // A cycle without a failure says nothing of either rule.
  train_on_cycle(m, views, std::vector<RankedOutcome>{{false, 9.0}, {false, 1.0}}, 1);
  EXPECT_EQ(m.rule_cycles, 1u);
  EXPECT_DOUBLE_EQ(m.first_failure_diff_sum, 0.9 - 1.0);
}

// testing::rate_history learned: on it the two comparisons disagree.
struct Trained {
  Prioritizer prioritizer;
  std::vector<std::string> names;
};
Trained trained_on_rates(std::uint64_t seed, AgentConfig config = {}) {
  const testing::RateHistory history = testing::rate_history(seed);
  Trained t{Prioritizer(config), history.names};
  for (const auto& results : history.cycles) t.prioritizer.learn(merge_retries(results));
  return t;
}

TEST(RankObjective, ASubsetsOrderDiffersWhereTheTwoComparisonsDisagree) {
  const Trained t = trained_on_rates(40);
  const AgentModel& m = t.prioritizer.model();
  ASSERT_NE(smith_first(m, RankObjective::all_failures), smith_first(m, RankObjective::first_failure));
  const auto found = t.prioritizer.histories_of(t.names);
  const auto whole = t.prioritizer.rank(t.names, found, ChangeSet{}, RankObjective::all_failures);
  const auto subset = t.prioritizer.rank(t.names, found, ChangeSet{}, RankObjective::first_failure);
  EXPECT_NE(whole, subset);
  EXPECT_EQ(whole, t.prioritizer.rank(t.names, found));  // every other overload ranks a whole order
  EXPECT_EQ(whole, t.prioritizer.rank(t.names, found, ChangeSet{}));
}

TEST(RankObjective, WithoutARuleChoiceBothObjectivesGiveOneOrder) {
  AgentConfig config;
  config.choose_rule = false;
  const Trained t = trained_on_rates(40, config);
  const auto found = t.prioritizer.histories_of(t.names);
  EXPECT_EQ(t.prioritizer.rank(t.names, found, ChangeSet{}, RankObjective::all_failures),
            t.prioritizer.rank(t.names, found, ChangeSet{}, RankObjective::first_failure));
}

}  // namespace
}  // namespace qprio::tcp
