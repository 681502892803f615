// AgentComparator must answer exactly as agent_before on every pair, so the ranking's merge sort makes the
// same decisions and returns the same order: checked on seeded random views with many ties (equal
// recencies, durations, scores and names) and models with and without evidence, under both priors.
#include "core/tcp/agent_ranking.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/rl/rng.h"
#include "core/tcp/comparator_sort.h"
#include "core/tcp/pairwise_agent.h"

namespace qprio::tcp {
namespace {

// Few distinct values per field, so most comparisons reach the tie-breaks.
std::vector<TestView> tied_views(rl::Rng& rng, std::size_t n, const std::vector<std::string>& names) {
  const double durations[] = {0.0, 0.5, 1.0, 2.5, 40.0};
  const double probabilities[] = {0.05, 0.2, 0.5};
  std::vector<TestView> views;
  for (std::size_t i = 0; i < n; ++i) {
    TestView v;
    v.is_new = rng.below(5) == 0;
    v.flaky = rng.below(4) == 0;
    v.failures_last10 = static_cast<std::uint8_t>(rng.below(7));
    const std::uint32_t recencies[] = {1, 2, 3, 7, 12, 40, RuleKey::kNeverFailed};
    v.rule.runs_since_failure = v.is_new ? RuleKey::kNeverFailed : recencies[rng.below(7)];
    v.rule.expected_duration = durations[rng.below(5)];
    v.rule.name = names[rng.below(names.size())];
    v.eps = 0.01;
    v.smith_p = probabilities[rng.below(3)];
    v.smith = v.smith_p / (v.rule.expected_duration + v.eps);
    v.calibrated = rng.below(6) == 0 ? 0.0 : probabilities[rng.below(3)] / (v.rule.expected_duration + v.eps);
    v.finish();
    views.push_back(v);
  }
  return views;
}

// A model whose states have evidence of every kind: enough cycles and a clear gain either way, too few
// cycles, a gain inside the standard error. Its two rule comparisons disagree: the whole order's prior is
// Smith's rule when `smith_prior`, a subset's the other rule.
AgentModel model_with_evidence(rl::Rng& rng, bool smith_prior) {
  AgentModel m = AgentModel::fresh({});
  for (int k = 0; k < 6000; ++k) {
    rl::StateValues& v = m.states.write(rng.below(m.states.states()));
    v.batches = static_cast<std::uint32_t>(rng.below(6));
    v.visits = 2 * v.batches;
    v.sum[1] = rng.uniform() - 0.5;
    v.sum[0] = rng.uniform() - 0.5;
    v.batch_gain_sq = rng.below(3) == 0 ? 1.0 : 1e-4;
  }
  m.rule_cycles = 10;
  m.rule_diff_sum = smith_prior ? 0.5 : -0.5;
  m.first_failure_diff_sum = -m.rule_diff_sum;
  return m;
}

constexpr RankObjective kObjectives[] = {RankObjective::all_failures, RankObjective::first_failure};

TEST(AgentComparator, AnswersAsAgentBeforeOnEveryPair) {
  rl::Rng rng(20261215);
  // Names with no shared prefix, and names sharing one, differing inside and beyond the 8 bytes after it,
  // with NUL and high bytes and one a prefix of another.
  const std::vector<std::vector<std::string>> name_sets = {
      {"a", "b", "org.x.T1", "org.x.T2", "org.x.T10", "org.y.T1", "b\x01", ""},
      {"p.a", std::string("p.a\0", 4), std::string("p.a\0b", 5), "p.ab", "p.abcdefghijk", "p.abcdefghijl", "p.abcdefgh",
       "p.abcdefg", "p.\xff", "p.\x7f", "p."}};
  for (const auto& names : name_sets) {
    for (const bool smith_prior : {false, true}) {
      for (int round = 0; round < 4; ++round) {
        const AgentModel m = model_with_evidence(rng, smith_prior);
        ASSERT_EQ(smith_first(m), smith_prior);
        ASSERT_EQ(smith_first(m, RankObjective::first_failure), !smith_prior);
        const std::vector<TestView> views = tied_views(rng, 120, names);
        for (const RankObjective objective : kObjectives) {
          AgentComparator before(m, views, false, objective);
          std::size_t learned = 0;
          for (std::size_t a = 0; a < views.size(); ++a) {
            for (std::size_t b = 0; b < views.size(); ++b) {
              ASSERT_EQ(before(a, b), agent_before(m, views[a], views[b], false, objective)) << a << " vs " << b;
              learned += preference(m, views[a], views[b]) ? 1 : 0;
            }
          }
          EXPECT_GT(learned, 0u);  // the learned branch was exercised, not only the priors
        }
      }
    }
  }
}

TEST(AgentComparator, RanksAsTheMergeSortWithAgentBefore) {
  rl::Rng rng(7);
  std::vector<std::string> names;
  for (int k = 0; k < 300; ++k) names.push_back("org.example.module" + std::to_string(k % 7) + ".Test" + std::to_string(k));
  for (const bool smith_prior : {false, true}) {
    for (const std::size_t n : {0u, 1u, 2u, 17u, 1000u, 4097u}) {
      const AgentModel m = model_with_evidence(rng, smith_prior);
      const std::vector<TestView> views = tied_views(rng, n, names);
      for (const RankObjective objective : kObjectives) {
        const auto reference = comparator_sort(
            n, [&](std::size_t a, std::size_t b) { return agent_before(m, views[a], views[b], false, objective); });
        EXPECT_EQ(rank_by_agent(m, views, false, objective), reference) << n;
      }
    }
  }
}

}  // namespace
}  // namespace qprio::tcp
