#include "core/tcp/prioritizer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <string>
#include <string_view>
#include <vector>

#include "core/rl/rng.h"

namespace qprio::tcp {
namespace {

std::vector<std::string> names(std::size_t n) {
  std::vector<std::string> v;
  v.reserve(n);
  for (std::size_t i = 0; i < n; ++i) v.push_back(std::to_string(i).insert(0, 1, 't'));
  return v;
}

// A seeded history: a few tests fail often, durations spread over two orders of magnitude.
std::vector<MergedResult> cycle_of(const std::vector<std::string>& tests, rl::Rng& rng) {
  std::vector<MergedResult> out;
  for (std::size_t i = 0; i < tests.size(); ++i) {
    MergedResult r;
    r.test = tests[i];
    r.attempts = 1;
    const double p = i % 10 == 0 ? 0.6 : 0.03;
    r.verdict = (rng.uniform() < p) ? Verdict::failed : Verdict::passed;
    r.duration = 0.1 * static_cast<double>(1 + (i * 37) % 100) * (0.9 + 0.2 * rng.uniform());
    out.push_back(std::move(r));
  }
  return out;
}

bool is_permutation_of_n(std::vector<std::size_t> p, std::size_t n) {
  std::sort(p.begin(), p.end());
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p[i] != i) return false;
  return p.size() == n;
}

Prioritizer trained(AgentConfig config, std::size_t tests, std::size_t cycles, std::uint64_t seed) {
  Prioritizer p(config);
  rl::Rng rng(seed);
  const auto t = names(tests);
  for (std::size_t c = 0; c < cycles; ++c) p.learn(cycle_of(t, rng));
  return p;
}

TEST(Prioritizer, ColdStartRanksEveryTestOnce) {
  const Prioritizer p;
  const auto t = names(17);
  EXPECT_TRUE(is_permutation_of_n(p.rank(t), 17));
  EXPECT_TRUE(p.rank({}).empty());
  EXPECT_EQ(p.known_tests(), 0u);
  EXPECT_EQ(p.history("t0"), nullptr);
}

TEST(Prioritizer, LearnFoldsTheCycleIntoHistories) {
  Prioritizer p;
  std::vector<MergedResult> cycle(3);
  cycle[0] = {"a", Verdict::failed, false, 1, 2.0, {}, {}};
  cycle[1] = {"b", Verdict::passed, false, 1, 1.0, {{"loc", 5.0}}, {}};
  cycle[2] = {"c", Verdict::skipped, false, 0, 0.0, {}, {}};
  const LearnReport r = p.learn(cycle);
  EXPECT_EQ(r.ranked_tests, 2u);
  EXPECT_EQ(r.failures, 1u);
  EXPECT_EQ(r.pairs_trained, 1u);
  EXPECT_EQ(p.cycles_seen(), 1u);
  EXPECT_EQ(p.known_tests(), 2u);
  ASSERT_NE(p.history("a"), nullptr);
  EXPECT_TRUE(p.history("a")->last_failed());
  EXPECT_EQ(p.history("b")->feature("loc"), 5.0);
  ASSERT_NE(p.history("c"), nullptr);  // skipped: recorded, not a run
  EXPECT_FALSE(p.history("c")->known());
  EXPECT_DOUBLE_EQ(p.expected_duration("a"), 2.0);
  EXPECT_DOUBLE_EQ(p.expected_duration("unknown"), 1.5);  // cold start: mean of known tests
}

// Of the pairs (frequent failer f, rare failer r) in which r is expected to take at least as long as f, the
// share the order runs f first. The agent optimises time to failure (APFDc), so a rare test far shorter than
// a frequent one may rightly go first; one at least as long never should.
double frequent_first_share(const Prioritizer& p, const std::vector<std::string>& t, const std::vector<std::size_t>& order) {
  std::vector<std::size_t> pos(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) pos[order[k]] = k;
  std::size_t pairs = 0, right = 0;
  for (std::size_t f = 0; f < t.size(); f += 10)
    for (std::size_t r = 0; r < t.size(); ++r)
      if (r % 10 != 0 && p.expected_duration(t[r]) >= p.expected_duration(t[f])) {
        ++pairs;
        right += pos[f] < pos[r];
      }
  return pairs == 0 ? 1.0 : static_cast<double>(right) / static_cast<double>(pairs);
}

TEST(Prioritizer, FrequentFailuresRankAheadOfRareOnesThatTakeAsLong) {
  const Prioritizer p = trained({}, 50, 40, 5);
  const auto t = names(50);
  const auto order = p.rank(t);
  ASSERT_TRUE(is_permutation_of_n(order, 50));
  EXPECT_GE(frequent_first_share(p, t, order), 0.9);
}

// Past the recency horizon a failure no longer moves a test ahead of a shorter one, but among tests of the
// same expected duration the one that failed, however long ago, goes before the ones that never did (the
// name decided that tie before; with unit durations it decided most of the order), the older failure after
// the newer one.
TEST(Prioritizer, AnOldFailureBreaksTheTieOfEqualDurationsButNotShortFirst) {
  Prioritizer p;
  const auto cycle = [](std::size_t c) {
    std::vector<MergedResult> out;
    for (const char* name : {"a_never", "b_old", "c_older", "d_short_never", "e_never"}) {
      MergedResult r;
      r.test = name;
      r.attempts = 1;
      r.duration = std::string_view(name) == "d_short_never" ? 0.5 : 1.0;
      const bool fails = (std::string_view(name) == "c_older" && c == 0) || (std::string_view(name) == "b_old" && c == 2);
      r.verdict = fails ? Verdict::failed : Verdict::passed;
      out.push_back(std::move(r));
    }
    return out;
  };
  const std::uint32_t cycles = p.config().recency_horizon + 6;  // both failures beyond the horizon
  for (std::size_t c = 0; c < cycles; ++c) p.learn(cycle(c));
  const std::vector<std::string> tests = {"a_never", "b_old", "c_older", "d_short_never", "e_never"};
  std::vector<std::string> ranked;
  for (std::size_t i : p.rank(tests)) ranked.push_back(tests[i]);
  EXPECT_EQ(ranked, (std::vector<std::string>{"d_short_never", "b_old", "c_older", "a_never", "e_never"}));
}

TEST(Prioritizer, LearningOnACopyLeavesTheOriginalAloneAndChangesTheCopy) {
  // The daemon learns on a copy and publishes it after the commit; readers keep ranking the original.
  // (That a cycle's own verdicts never reach its ranking is checked where it could happen, in the
  // replay harness: ReplayLeakage.)
  const Prioritizer base = trained({}, 40, 25, 9);
  const auto t = names(40);
  const auto before = base.rank(t);
  rl::Rng rng(21);
  bool some_copy_moved = false;
  for (int trial = 0; trial < 5; ++trial) {
    Prioritizer copy = base;
    auto cycle = cycle_of(t, rng);
    // Make the cycle's news unmistakable: tests that never failed so far fail now, and take no time.
    for (std::size_t i = 1; i < cycle.size(); i += 10) {
      cycle[i].verdict = Verdict::failed;
      cycle[i].duration = 0.0;
    }
    copy.learn(cycle);
    some_copy_moved = some_copy_moved || copy.rank(t) != before;
    EXPECT_EQ(base.rank(t), before);
  }
  EXPECT_TRUE(some_copy_moved) << "learning a cycle never changed the next order";
}

TEST(Prioritizer, DeterministicPerSeed) {
  AgentConfig c;
  c.seed = 3;
  c.max_pairs = 200;  // force sampling and exploration to matter
  const Prioritizer a = trained(c, 60, 20, 1), b = trained(c, 60, 20, 1);
  EXPECT_EQ(a.model(), b.model());
  EXPECT_EQ(a.rank(names(60)), b.rank(names(60)));
  c.seed = 4;
  const Prioritizer other = trained(c, 60, 20, 1);
  EXPECT_NE(other.model(), a.model());
}

TEST(Prioritizer, RestoreContinuesExactlyWhereItStopped) {
  Prioritizer original = trained({}, 30, 10, 2);
  std::vector<std::pair<std::string, TestHistory>> histories;
  for (const auto& n : names(30)) histories.emplace_back(n, TestHistory::from_bytes(original.history(n)->to_bytes()));
  Prioritizer restored =
      Prioritizer::restore(AgentModel::from_bytes(original.model().to_bytes()), std::move(histories), original.cycles_seen());
  const auto t = names(32);
  EXPECT_EQ(restored.rank(t), original.rank(t));
  EXPECT_EQ(restored.known_tests(), original.known_tests());
  EXPECT_DOUBLE_EQ(restored.expected_duration("new"), original.expected_duration("new"));
  rl::Rng r1(8), r2(8);
  original.learn(cycle_of(names(30), r1));
  restored.learn(cycle_of(names(30), r2));
  EXPECT_EQ(restored.model(), original.model());
}

TEST(Prioritizer, RestoreRejectsAModelOfAnotherEncoding) {
  AgentModel m = AgentModel::fresh({});
  m.encoding_version += 1;
  EXPECT_THROW(Prioritizer::restore(m, {}, 0), DecodeError);
}

TEST(Prioritizer, TenThousandTestCycleTrainsAndRanks) {
  Prioritizer p;
  const auto t = names(10000);
  rl::Rng rng(4);
  for (int c = 0; c < 3; ++c) {
    const LearnReport r = p.learn(cycle_of(t, rng));
    EXPECT_EQ(r.ranked_tests, 10000u);
    EXPECT_LE(r.pairs_trained, p.config().max_pairs);
    EXPECT_GT(r.pairs_trained, 0u);
  }
  const auto order = p.rank(t);
  ASSERT_TRUE(is_permutation_of_n(order, 10000));
  // The tenth of tests that fail often run ahead of the rare failers that take as long (random: 50%).
  EXPECT_GE(frequent_first_share(p, t, order), 0.9);
}

TEST(Prioritizer, InvalidConfigIsRejected) {
  AgentConfig c;
  c.evidence_z = -0.1;
  EXPECT_THROW(Prioritizer{c}, ConfigError);
  c = {};
  c.min_failing_cycles = 0;
  EXPECT_THROW(Prioritizer{c}, ConfigError);
  c = {};
  c.recency_horizon = 0;
  EXPECT_THROW(Prioritizer{c}, ConfigError);
  c = {};
  c.max_pairs = 0;
  EXPECT_THROW(Prioritizer{c}, ConfigError);
}

TEST(Prioritizer, DuplicateNamesAreRankedAsEntries) {
  const Prioritizer p = trained({}, 5, 3, 1);
  const std::vector<std::string> t = {"t1", "t1", "zz", "t2"};
  EXPECT_TRUE(is_permutation_of_n(p.rank(t), 4));
}

}  // namespace
}  // namespace qprio::tcp
