// rank_by_agent sorts flat keys (the prior's position, each test's category and logs) instead of calling
// agent_before through indices, and skips the merge when no pair state has evidence. Its orders must equal
// the merge sort with agent_before on every input: checked on seeded random views (many ties, repeated
// names, names sharing long prefixes) against models without evidence, with random evidence, and trained
// by a Prioritizer on seeded cycles, under both priors and several recency horizons.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/rl/rng.h"
#include "core/tcp/agent_ranking.h"
#include "core/tcp/comparator_sort.h"
#include "core/tcp/pairwise_agent.h"
#include "core/tcp/prioritizer.h"
#include "tests/support/random_views.h"

namespace qprio::tcp {
namespace {

using qprio::testing::random_evidence;
using qprio::testing::random_views;

std::vector<std::size_t> reference_order(const AgentModel& m, const std::vector<TestView>& views) {
  return comparator_sort(views.size(), [&](std::size_t a, std::size_t b) { return agent_before(m, views[a], views[b]); });
}

std::vector<std::string> name_pool(rl::Rng& rng, std::size_t n) {
  const std::vector<std::string> prefixes = {"", "org.example.module", "p.abcdefgh", "x"};
  const std::string& prefix = prefixes[rng.below(prefixes.size())];
  std::vector<std::string> names;
  for (std::size_t k = 0; k < n; ++k) {
    std::string name = prefix;
    const std::size_t len = rng.below(14);
    for (std::size_t c = 0; c < len; ++c) name += "ab\x01\xffz0."[rng.below(7)];
    names.push_back(std::move(name));
  }
  return names;
}

TEST(AgentKeyedRank, EqualsTheMergeSortWithAgentBefore) {
  rl::Rng rng(20261219);
  for (int round = 0; round < 120; ++round) {
    AgentConfig config;
    config.recency_horizon = rng.below(2) == 0 ? config.recency_horizon : static_cast<std::uint32_t>(1 + rng.below(20));
    const std::size_t writes = round % 3 == 0 ? 0 : rng.below(3) == 0 ? 20 : 4000;
    AgentModel m = random_evidence(rng, config, writes);
    if (rng.below(2) == 0) {
      m.rule_cycles = 10;
      m.rule_diff_sum = 0.5;
    }
    const std::vector<std::string> names = name_pool(rng, 1 + rng.below(400));
    const std::size_t n = rng.below(5) == 0 ? rng.below(4) : rng.below(1500);
    const std::vector<TestView> views = random_views(rng, n, names);
    ASSERT_EQ(rank_by_agent(m, views), reference_order(m, views)) << round;
  }
}

TEST(AgentKeyedRank, EqualsTheMergeSortOnATrainedModel) {
  // Cycles with recurring failures train real evidence; every cycle's order is compared before it is learned.
  for (const bool choose_rule : {false, true}) {
    AgentConfig config;
    config.choose_rule = choose_rule;
    Prioritizer p(config);
    rl::Rng rng(choose_rule ? 5 : 6);
    std::vector<std::string> names;
    for (int k = 0; k < 600; ++k) names.push_back("org.example.m" + std::to_string(k % 9) + ".T" + std::to_string(k));
    for (int cycle = 0; cycle < 40; ++cycle) {
      std::vector<MergedResult> results;
      for (int k = 0; k < 600; ++k) {
        if (rng.below(10) == 0) continue;
        MergedResult r;
        r.test = names[static_cast<std::size_t>(k)];
        const bool fragile = k % 23 == 1;
        r.verdict = (fragile ? rng.uniform() < 0.4 : rng.uniform() < 0.01) ? Verdict::failed : Verdict::passed;
        r.duration = static_cast<double>(k % 7) * 0.5;
        r.attempts = 1;
        results.push_back(std::move(r));
      }
      std::vector<const TestHistory*> found;
      std::vector<TestView> views;
      const double eps = smith_eps(p.median_expected_duration());
      for (const MergedResult& r : results) {
        const TestHistory* h = p.history(r.test);
        views.push_back(TestView::of(h, p.expected_duration(h), eps, r.test, p.model().failure_prior()));
      }
      ASSERT_EQ(rank_by_agent(p.model(), views), reference_order(p.model(), views)) << cycle;
      p.learn(results);
    }
    EXPECT_GT(p.model().failing_cycles, 3u);
  }
}

}  // namespace
}  // namespace qprio::tcp
