// The change in the Prioritizer: an empty change ranks exactly as no change; the change prior is
// chosen by evidence; the evidence survives restore; and the keyed ranking equals the comparator.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/tcp/agent_prior.h"
#include "core/tcp/agent_ranking.h"
#include "core/tcp/comparator_sort.h"
#include "core/tcp/pairwise_agent.h"
#include "core/tcp/prioritizer.h"

namespace qprio::tcp {
namespace {

MergedResult result(std::string test, bool failed) {
  MergedResult r;
  r.test = std::move(test);
  r.verdict = failed ? Verdict::failed : Verdict::passed;
  r.attempts = 1;
  r.duration = 1.0;
  return r;
}

// Forty suites; in each cycle one of them breaks, and the change touches exactly its source file.
std::vector<std::string> suites() {
  std::vector<std::string> names;
  for (int i = 0; i < 40; ++i) names.push_back(std::string("org.acme.Widget") += std::to_string(i) += "Suite");
  return names;
}
std::string source_of(int i) { return (std::string("src/main/org/acme/Widget") += std::to_string(i)) += ".scala"; }

Prioritizer trained(int cycles) {
  Prioritizer p;
  const std::vector<std::string> names = suites();
  for (int c = 0; c < cycles; ++c) {
    const int broken = (c * 7) % 40;
    std::vector<MergedResult> cycle;
    for (int i = 0; i < 40; ++i) cycle.push_back(result(names[i], i == broken));
    p.learn(cycle, ChangeSet({source_of(broken), "README.md"}));
  }
  return p;
}

TEST(ChangePrior, AnEmptyChangeRanksExactlyAsNoChange) {
  const Prioritizer p = trained(30);
  const std::vector<std::string> names = suites();
  EXPECT_EQ(p.rank(names, p.histories_of(names), ChangeSet{}), p.rank(names));
}

TEST(ChangePrior, HistoryPriorUntilThereIsEvidence) {
  AgentModel m = AgentModel::fresh({});
  EXPECT_EQ(change_prior(m, true), ChangePrior::history);
  m.change_rule_cycles = m.config.min_failing_cycles;
  m.change_rule_sum = {2.0, 2.5, 1.0, 2.4};
  EXPECT_EQ(change_prior(m, true), ChangePrior::own_file_first);
  EXPECT_EQ(change_prior(m, false), ChangePrior::history);  // no change: always the history prior
  m.change_rule_sum = {2.0, 2.0, 2.0, 2.0};
  EXPECT_EQ(change_prior(m, true), ChangePrior::history);  // ties keep the history order
}

TEST(ChangePrior, TheTestWhoseOwnFileChangedLeadsOnceLearned) {
  const Prioritizer p = trained(30);
  const std::vector<std::string> names = suites();
  for (int broken : {3, 17, 38}) {
    const auto order = p.rank(names, p.histories_of(names), ChangeSet({source_of(broken)}));
    EXPECT_EQ(names[order.front()], names[broken]);
  }
  EXPECT_NE(change_prior(p.model(), true), ChangePrior::history);
}

TEST(ChangePrior, EvidenceSurvivesRestore) {
  const Prioritizer p = trained(30);
  std::vector<std::pair<std::string, TestHistory>> histories;
  p.for_each_history([&](std::string_view name, const TestHistory& h) { histories.emplace_back(std::string(name), h); });
  const Prioritizer back = Prioritizer::restore(AgentModel::from_bytes(p.model().to_bytes()), histories, p.cycles_seen(),
                                                ChangeEvidence::from_bytes(p.change_evidence().to_bytes()));
  EXPECT_EQ(back.change_evidence(), p.change_evidence());
  const std::vector<std::string> names = suites();
  const ChangeSet change({source_of(11), "src/main/org/acme/Other.scala"});
  EXPECT_EQ(back.rank(names, back.histories_of(names), change), p.rank(names, p.histories_of(names), change));
}

// A cycle's change read once (cycle_change_signals) ranks and trains exactly as the overloads that read
// it themselves: the daemon's evaluation and learning share one reading.
TEST(ChangePrior, SignalsReadOnceRankAndLearnAsReadingTheChangeTwice) {
  const Prioritizer base = trained(30);
  const std::vector<std::string> names = suites();
  std::vector<MergedResult> cycle;
  for (int i = 0; i < 40; ++i) cycle.push_back(result(names[i], i == 12 || i == 30));
  cycle[7].verdict = Verdict::skipped;
  const ChangeSet change({source_of(12), "src/main/org/acme/Other.scala"});
  std::vector<Prioritizer::TestId> ids;
  for (const auto& r : cycle) ids.push_back(base.id_of(r.test));
  const std::vector<ChangeSignal> signals = base.cycle_change_signals(cycle, ids, change);
  ASSERT_EQ(signals.size(), cycle.size());
  EXPECT_TRUE(signals[12].own);

  std::vector<std::string_view> ranked;
  std::vector<ChangeSignal> ranked_signals;
  for (std::size_t k = 0; k < cycle.size(); ++k) {
    if (cycle[k].skipped()) continue;
    ranked.push_back(cycle[k].test);
    ranked_signals.push_back(signals[k]);
  }
  const auto found = base.histories_of(ranked);
  EXPECT_EQ(base.rank(ranked, found, std::span<const ChangeSignal>(ranked_signals)), base.rank(ranked, found, change));
  EXPECT_EQ(base.rank(ranked, found, std::span<const ChangeSignal>{}), base.rank(ranked, found));

  Prioritizer once = base, twice = base;
  once.learn(cycle, ids, change, signals);
  twice.learn(cycle, ids, change);
  EXPECT_EQ(once.model().to_bytes(), twice.model().to_bytes());
  EXPECT_EQ(once.change_evidence(), twice.change_evidence());
  EXPECT_TRUE(base.cycle_change_signals(cycle, ids, ChangeSet{}).empty());
}

TEST(ChangePrior, KeyedRankingEqualsTheComparatorUnderEveryPrior) {
  Prioritizer p = trained(30);
  const std::vector<std::string> names = suites();
  const auto found = p.histories_of(names);
  const ChangeSet change({source_of(5), source_of(9)});
  std::vector<std::string_view> views_names(names.begin(), names.end());
  const auto signals = p.change_signals_of(views_names, found, change);
  std::vector<TestView> views;
  for (std::size_t i = 0; i < names.size(); ++i) {
    TestView v = TestView::of(found[i], p.expected_duration(found[i]), smith_eps(p.median_expected_duration()), names[i],
                              p.model().failure_prior());
    v.change_level = change_level(signals[i]);
    v.change_evidence = signals[i].co_failure + signals[i].names;
    v.change_score = static_cast<double>(i % 7);
    views.push_back(v);
  }
  for (std::size_t prior = 0; prior < kChangePriors; ++prior) {
    AgentModel m = p.model();
    m.change_rule_cycles = 10;
    m.change_rule_sum = {};
    m.change_rule_sum[prior] = 1.0;
    const auto keyed = rank_by_agent(m, views, true);
    const auto reference = comparator_sort(views.size(), [&](std::size_t a, std::size_t b) {
      return agent_before(m, views[a], views[b], true);
    });
    EXPECT_EQ(keyed, reference) << "prior " << prior;
  }
}

}  // namespace
}  // namespace qprio::tcp
