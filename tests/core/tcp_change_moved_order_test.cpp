// The shortcuts of a POST with changed files must answer exactly what the long way answers:
//   rank_by_agent_with_change / Prioritizer::rank_and_compare: the order with the change, and whether it
//     differs from the order without it (change_moved_order), against both rankings done in full, on
//     seeded random views and models under every change prior, with and without trailing tests;
//   PriorOrders: learning with the orders an evaluation sorted gives the model learning alone gives, and
//     orders bound to other views are not used;
//   the ChangeSet's keys and the name signal against their plain definitions.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "core/rl/rng.h"
#include "core/tcp/agent_prior.h"
#include "core/tcp/agent_ranking.h"
#include "core/tcp/change_set.h"
#include "core/tcp/change_signals.h"
#include "core/tcp/prior_orders.h"
#include "core/tcp/prioritizer.h"
#include "core/tcp/test_file.h"
#include "tests/support/random_views.h"

namespace qprio::tcp {
namespace {

using qprio::testing::random_views;

std::vector<TestView> without_change(std::vector<TestView> views) {
  for (TestView& v : views) {
    v.change_level = 0;
    v.change_score = 0.0;
    v.change_evidence = 0.0;
  }
  return views;
}

AgentModel random_model(rl::Rng& rng, std::size_t writes, std::size_t prior) {
  AgentModel m = qprio::testing::random_evidence(rng, {}, writes);
  m.change_rule_cycles = 10;
  m.change_rule_sum[prior] = 1.0;
  if (rng.below(2) == 0) {
    m.rule_cycles = 10;
    m.rule_diff_sum = 0.5;
  }
  return m;
}

TEST(ChangeMovedOrder, OneMergeAnswersAsBothRankings) {
  rl::Rng rng(20261224);
  std::size_t moved = 0, kept = 0;
  for (int round = 0; round < 240; ++round) {
    const std::size_t prior = static_cast<std::size_t>(round) % kChangePriors;
    const std::size_t writes = round % 5 == 0 ? 0 : rng.below(2) == 0 ? 30 : 6000;
    const AgentModel m = random_model(rng, writes, prior);
    std::vector<std::string> names;
    for (std::size_t k = 0, pool = 1 + rng.below(300); k < pool; ++k) names.push_back("org.x.T" + std::to_string(rng.below(1000)));
    const std::size_t n = rng.below(6) == 0 ? rng.below(3) : rng.below(800);
    // Every few rounds a change that says nothing of any test, or nothing of one's own file.
    std::vector<TestView> views = random_views(rng, n, names, round % 7 != 0);
    if (round % 4 == 1)
      for (TestView& v : views) v.change_level &= static_cast<std::uint8_t>(~kOwnLevel);
    const std::vector<std::size_t> with = rank_by_agent(m, views, true);
    const bool differs = with != rank_by_agent(m, without_change(views), false);
    const ChangeRanking r = rank_by_agent_with_change(m, views);
    ASSERT_EQ(r.order, with) << round;
    ASSERT_EQ(r.moved, differs) << round;
    PriorOrders orders;
    const ChangeRanking cached = rank_by_agent_with_change(m, views, &orders);
    ASSERT_EQ(cached.order, with) << round;
    ASSERT_EQ(cached.moved, differs) << round;
    (differs ? moved : kept) += 1;
  }
  EXPECT_GT(moved, 20u);
  EXPECT_GT(kept, 20u);
}

MergedResult result(std::string test, Verdict verdict, double duration) {
  MergedResult r;
  r.test = std::move(test);
  r.verdict = verdict;
  r.attempts = 1;
  r.duration = duration;
  return r;
}

std::string test_name(int k) { return "org.example.module" + std::to_string(k % 7) + ".Test" + std::to_string(k); }
std::string file_name(int f) { return "src/org/example/module" + std::to_string(f % 7) + "/File" + std::to_string(f / 7) + ".java"; }

// A cycle of 120 tests where a fragile few fail, some skipped (a test only ever skipped trails the others).
std::vector<MergedResult> cycle_of(rl::Rng& rng) {
  std::vector<MergedResult> cycle;
  for (int k = 0; k < 120; ++k) {
    const bool fragile = k % 11 == 2;
    const bool failed = fragile ? rng.uniform() < 0.5 : rng.uniform() < 0.01;
    const Verdict v = k % 40 == 7 ? Verdict::skipped : failed ? Verdict::failed : Verdict::passed;
    cycle.push_back(result(test_name(k), v, 0.1 + static_cast<double>(k % 13)));
  }
  return cycle;
}

ChangeSet change_of(rl::Rng& rng, int files) {
  std::vector<std::string> changed;
  for (int i = 0; i < files; ++i) changed.push_back(file_name(static_cast<int>(rng.below(70))));
  if (rng.below(3) == 0) changed.push_back("src/org/example/module1/Test" + std::to_string(rng.below(120)) + ".java");
  return ChangeSet(changed);
}

// The service's path of one POST: signals read once, the evaluation's ranking (its orders kept), then
// learning on a copy with those orders; against learning on a copy without them, and both rankings in full.
TEST(ChangeMovedOrder, APostsSharedOrdersLearnAsLearningAlone) {
  rl::Rng rng(7);
  Prioritizer p;
  for (int c = 0; c < 120; ++c) {
    const std::vector<MergedResult> cycle = cycle_of(rng);
    const ChangeSet change = change_of(rng, c % 9 == 0 ? 0 : 1 + static_cast<int>(rng.below(12)));
    std::vector<Prioritizer::TestId> ids;
    for (const auto& r : cycle) ids.push_back(p.id_of(r.test));
    const std::vector<ChangeSignal> signals = p.cycle_change_signals(cycle, ids, change);
    std::vector<std::string_view> ranked;
    std::vector<const TestHistory*> found;
    std::vector<ChangeSignal> ranked_signals;
    for (std::size_t k = 0; k < cycle.size(); ++k) {
      if (cycle[k].skipped()) continue;
      ranked.push_back(cycle[k].test);
      found.push_back(p.history_at(ids[k]));
      if (!signals.empty()) ranked_signals.push_back(signals[k]);
    }
    PriorOrders orders;
    const auto compared = p.rank_and_compare(ranked, found, ranked_signals, &orders);
    const auto with = p.rank(ranked, found, std::span<const ChangeSignal>(ranked_signals));
    ASSERT_EQ(compared.order, with) << c;
    ASSERT_EQ(compared.moved, with != p.rank(ranked, found)) << c;
    if (!change.empty()) {
      // Every name of the cycle, as prioritize is asked: the tests only ever skipped trail the others.
      std::vector<std::string_view> all;
      for (const auto& r : cycle) all.push_back(r.test);
      const auto all_found = p.histories_of(all);
      const auto all_compared = p.rank_and_compare(all, all_found, p.change_signals_of(all, all_found, change));
      const auto all_with = p.rank(all, all_found, change);
      ASSERT_EQ(all_compared.order, all_with) << c;
      ASSERT_EQ(all_compared.moved, all_with != p.rank(all, all_found)) << c;
    }
    Prioritizer shared = p, alone = p;
    shared.learn(cycle, ids, change, signals, &orders);
    alone.learn(cycle, ids, change, signals);
    ASSERT_EQ(shared.model().to_bytes(), alone.model().to_bytes()) << c;
    // Orders of other views (a ranking of fewer tests) are not read.
    if (ranked.size() > 10) {
      PriorOrders other;
      const std::size_t half = ranked.size() / 2;
      (void)p.rank_and_compare(std::span(ranked).first(half), std::span(found).first(half),
                               std::span<const ChangeSignal>(ranked_signals).first(signals.empty() ? 0 : half), &other);
      Prioritizer mismatched = p;
      mismatched.learn(cycle, ids, change, signals, &other);
      ASSERT_EQ(mismatched.model().to_bytes(), alone.model().to_bytes()) << c;
    }
    p = std::move(alone);
  }
  EXPECT_GT(p.model().change_rule_cycles, 50u);
}

TEST(ChangeSetKeys, AreEveryFileAndDirectoryOnceInOrder) {
  rl::Rng rng(3);
  const std::vector<std::string> parts = {"a", "b", "a-b", "a.b", "ab", "a/"};
  for (int round = 0; round < 300; ++round) {
    std::vector<std::string> files;
    for (std::size_t i = 0, count = 1 + rng.below(30); i < count; ++i) {
      std::string f;
      for (std::size_t d = 0, depth = 1 + rng.below(4); d < depth; ++d) f += (d ? "/" : "") + parts[rng.below(parts.size())];
      files.push_back(f);
    }
    std::vector<std::string> expected;
    for (std::string f : files) {
      while (f.size() > 2 && f.compare(0, 2, "./") == 0) f.erase(0, 2);
      expected.push_back(f);
      for (std::size_t slash = f.find('/'); slash != std::string::npos; slash = f.find('/', slash + 1))
        expected.push_back(f.substr(0, slash + 1));
    }
    std::sort(expected.begin(), expected.end());
    expected.erase(std::unique(expected.begin(), expected.end()), expected.end());
    const ChangeSet c(files);
    ASSERT_EQ(std::vector<std::string>(c.keys().begin(), c.keys().end()), expected) << round;
  }
}

// The name signal as defined: the share of a test's distinct tokens' idf weight (over the subjects) that
// the change mentions, summed in the order of the tokens' hashes.
double reference_names(const ChangeSet& change, std::span<const ChangeSubject> subjects, std::size_t i) {
  const auto tokens_of = [](const ChangeSubject& s) {
    std::vector<std::uint64_t> t;
    name_token_hashes(s.test, t);
    if (!s.file.empty()) name_token_hashes(s.file, t);
    std::sort(t.begin(), t.end());
    t.erase(std::unique(t.begin(), t.end()), t.end());
    return t;
  };
  const std::vector<std::uint64_t> mine = tokens_of(subjects[i]);
  double total = 0.0, shared = 0.0;
  for (const std::uint64_t token : mine) {
    std::uint32_t df = 0;
    for (const ChangeSubject& s : subjects) {
      const auto t = tokens_of(s);
      df += std::binary_search(t.begin(), t.end(), token) ? 1 : 0;
    }
    const double idf = std::log(static_cast<double>(subjects.size()) / df);
    total += idf;
    if (change.has_token_hash(token)) shared += idf;
  }
  return total > 0.0 ? shared / total : 0.0;
}

TEST(ChangeSignalNames, EqualTheirDefinition) {
  rl::Rng rng(11);
  const std::vector<std::string> words = {"Block", "manager", "HTTPServer", "io", "Suite", "x", "net2", "spark"};
  for (int round = 0; round < 40; ++round) {
    std::vector<std::string> tests, files;
    for (std::size_t i = 0, n = 2 + rng.below(60); i < n; ++i) {
      std::string t = "org.";
      for (std::size_t w = 0, count = 1 + rng.below(4); w < count; ++w) t += words[rng.below(words.size())];
      tests.push_back(t + "." + std::to_string(i));
      files.push_back(rng.below(3) == 0 ? "src/" + words[rng.below(words.size())] + ".scala" : "");
    }
    std::vector<std::string> changed;
    for (std::size_t i = 0, n = 1 + rng.below(5); i < n; ++i)
      changed.push_back("core/" + words[rng.below(words.size())] + "/" + words[rng.below(words.size())] + ".scala");
    const ChangeSet change(changed);
    std::vector<ChangeSubject> subjects;
    for (std::size_t i = 0; i < tests.size(); ++i) subjects.push_back(ChangeSubject{tests[i], files[i]});
    const std::vector<ChangeSignal> signals = change_signals(change, ChangeEvidence{}, subjects);
    for (std::size_t i = 0; i < subjects.size(); ++i) ASSERT_EQ(signals[i].names, reference_names(change, subjects, i)) << round;
  }
}

}  // namespace
}  // namespace qprio::tcp
