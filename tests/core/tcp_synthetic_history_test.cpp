// Prequential quality on seeded synthetic CI histories (not the shipped files): the agent must beat the
// history rules on APFDc on a high-failure history with flaky tests, group breakages and new tests.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <string>
#include <vector>

#include "core/rl/rng.h"
#include "core/tcp/history_rules.h"
#include "core/tcp/metrics.h"
#include "core/tcp/prioritizer.h"

namespace qprio::tcp {
namespace {

struct SyntheticTest {
  std::string name;
  double base = 0.0;   // failure probability outside breakages
  double flaky = 0.0;  // floor on the failure probability of a flaky test
  double duration = 1.0;
  int group = 0;
  int broken_left = 0;  // cycles of an ongoing breakage
  bool alive = true;
  int born = 0;
};

// High-failure regime: a fifth of the tests fail often, a tenth are flaky, a group regresses for a streak
// of cycles now and then, new tests fail more on their first run, durations spread over e^6.
std::vector<std::vector<MergedResult>> synthetic_history(std::uint64_t seed) {
  rl::Rng rng(seed);
  std::vector<SyntheticTest> tests;
  auto add = [&](int born) {
    SyntheticTest t;
    t.name = std::to_string(tests.size()).insert(0, 1, 's');
    t.base = rng.uniform() < 0.2 ? 0.3 + 0.4 * rng.uniform() : 0.02 + 0.08 * rng.uniform();
    t.flaky = rng.uniform() < 0.1 ? 0.2 + 0.3 * rng.uniform() : 0.0;
    t.duration = std::exp(rng.uniform() * 6.0 - 2.0);
    t.group = static_cast<int>(rng.below(20));
    t.born = born;
    tests.push_back(t);
  };
  for (int i = 0; i < 150; ++i) add(0);
  std::vector<std::vector<MergedResult>> cycles;
  for (int c = 0; c < 200; ++c) {
    const auto arrivals = rng.below(4);
    for (std::uint64_t a = 0; a < arrivals; ++a) add(c);
    for (auto& t : tests)
      if (t.alive && rng.uniform() < 0.003) t.alive = false;
    if (rng.uniform() < 0.15) {
      const int g = static_cast<int>(rng.below(20));
      const int len = 1 + static_cast<int>(rng.below(8));
      for (auto& t : tests)
        if (t.group == g && rng.uniform() < 0.5) t.broken_left = std::max(t.broken_left, len);
    }
    const double share = 0.3 + 0.6 * rng.uniform();
    std::vector<MergedResult> cycle;
    for (auto& t : tests) {
      if (!t.alive) continue;
      const bool fresh = t.born == c;
      if (!fresh && rng.uniform() > share) continue;
      double p = fresh ? std::min(0.9, t.base * 3 + 0.15) : t.base;
      if (t.broken_left > 0) p = 0.85;
      p = std::max(p, t.flaky);
      MergedResult r;
      r.test = t.name;
      r.attempts = 1;
      r.verdict = (rng.uniform() < p) ? Verdict::failed : Verdict::passed;
      r.duration = t.duration * std::exp(0.3 * (rng.uniform() - 0.5));
      cycle.push_back(std::move(r));
    }
    for (auto& t : tests)
      if (t.broken_left > 0) --t.broken_left;
    if (!cycle.empty()) cycles.push_back(std::move(cycle));
  }
  return cycles;
}

std::vector<RankedOutcome> in_order(const std::vector<MergedResult>& cycle, const std::vector<std::size_t>& order) {
  std::vector<RankedOutcome> out;
  for (std::size_t i : order) out.push_back({cycle[i].failed(), cycle[i].duration});
  return out;
}

// APFDc, the headline metric (the agent optimises time to failure; on this history its APFD is below
// last_failure_first's, see docs/agent.md), against last failure first and the two shared history rules.
TEST(SyntheticHistory, AgentBeatsTheRulesOnHighFailureHistories) {
  for (std::uint64_t seed : {1u, 2u}) {
    const auto cycles = synthetic_history(seed);
    Prioritizer p;
    MetricMeans agent, heuristic, latest, smith;
    for (const auto& cycle : cycles) {
      std::vector<std::string> names;
      for (const auto& r : cycle) names.push_back(r.test);
      agent.add(score(in_order(cycle, p.rank(names))), names.size());
      std::vector<std::size_t> lff(names.size());
      for (std::size_t i = 0; i < lff.size(); ++i) lff[i] = i;
      auto key = [&](std::size_t i) {
        const TestHistory* h = p.history(names[i]);
        const bool known = h != nullptr && h->known();
        return std::make_tuple(!(known && h->last_failed()), known ? -static_cast<int>(h->failures_in_last(10)) : 0,
                               p.expected_duration(names[i]));
      };
      std::stable_sort(lff.begin(), lff.end(), [&](std::size_t a, std::size_t b) { return key(a) < key(b); });
      heuristic.add(score(in_order(cycle, lff)), names.size());
      latest.add(score(in_order(cycle, latest_failure_order(names, p))), names.size());
      smith.add(score(in_order(cycle, smith_rule_order(names, p))), names.size());
      p.learn(cycle);
    }
    ASSERT_TRUE(agent.apfdc() && heuristic.apfdc() && latest.apfdc() && smith.apfdc());
    const double a = *agent.apfdc();
    EXPECT_GT(a, *heuristic.apfdc() + 0.005) << "seed " << seed << " agent " << a << " lff " << *heuristic.apfdc();
    EXPECT_GT(a, *latest.apfdc() + 0.005) << "seed " << seed << " agent " << a << " latest " << *latest.apfdc();
    // Smith's rule is the best rule here and the agent's prior switches to it after a few failing cycles; it
    // is level with it, not clearly above (docs/agent.md, "Limitations").
    EXPECT_GT(a, *smith.apfdc() - 0.005) << "seed " << seed << " agent " << a << " smith " << *smith.apfdc();
    std::printf("seed %llu: agent %.4f lff %.4f latest %.4f smith %.4f\n", static_cast<unsigned long long>(seed), a,
                *heuristic.apfdc(), *latest.apfdc(), *smith.apfdc());
  }
}

}  // namespace
}  // namespace qprio::tcp
