// The prequential harness end to end on a small fixture: counts, hand-computed baseline scores,
// the agent scored exactly as the Prioritizer ranks, and determinism per seed.
#include "core/replay/replay.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>

#include "core/replay/baselines.h"
#include "core/util/percentile.h"
#include "core/replay/replay_json.h"
#include "core/rl/rng.h"
#include "core/tcp/prioritizer.h"
#include "tests/support/paths.h"

namespace qprio::replay {
namespace {

constexpr double kEps = 1e-12;

Dataset small_fixture() { return read_dataset(testing::fixtures_dir() / "replay" / "qprio_small.csv", Format::csv); }

const tcp::CycleScores& scores(const CycleRecord& r, Ranker k) { return r.scores[static_cast<std::size_t>(k)]; }

std::vector<CycleRecord> replay_records(const Dataset& d, const ReplayOptions& o, ReplaySummary* summary = nullptr) {
  std::vector<CycleRecord> records;
  const ReplaySummary s = replay(d, o, [&](const CycleRecord& r, std::size_t total) {
    EXPECT_EQ(total, d.cycles.size());
    records.push_back(r);
  });
  if (summary) *summary = s;
  return records;
}

TEST(ReplaySummary, CountsCyclesTestsRowsAndMergedRows) {
  ReplaySummary s;
  const auto records = replay_records(small_fixture(), {}, &s);
  EXPECT_EQ(s.cycles, 3u);
  EXPECT_EQ(s.cycles_with_failures, 2u);
  EXPECT_EQ(s.tests, 4u);  // alpha, beta, gamma, delta
  EXPECT_EQ(s.rows, 9u);
  EXPECT_EQ(s.merged_rows, 8u);  // c2's alpha retry merges
  ASSERT_EQ(records.size(), 3u);
  EXPECT_EQ(records[0].cycle, "c1");
  EXPECT_EQ(records[0].tests, 2u);  // gamma was skipped: recorded, not ranked
  EXPECT_EQ(records[0].merged, 3u);
  EXPECT_EQ(records[0].failures, 1u);
  EXPECT_EQ(records[1].rows, 4u);
  EXPECT_EQ(records[1].tests, 3u);
  EXPECT_EQ(records[1].failures, 2u);  // the flaky alpha and the erroring delta
  EXPECT_EQ(records[2].failures, 0u);
  EXPECT_GE(s.train_ms_per_cycle.p99, s.train_ms_per_cycle.median);
  EXPECT_GE(s.rank_ms_per_cycle.p99, s.rank_ms_per_cycle.median);
}

TEST(ReplayBaselines, OptimalMatchesHandComputedScores) {
  const auto r = replay_records(small_fixture(), {});
  // c1: [beta F 0.5, alpha P 1.5]
  EXPECT_NEAR(*scores(r[0], Ranker::optimal).apfd, 0.75, kEps);
  EXPECT_NEAR(*scores(r[0], Ranker::optimal).apfdc, 0.875, kEps);
  // c2: [delta F 2.0, alpha F 2.25, beta P 0.5]
  EXPECT_NEAR(*scores(r[1], Ranker::optimal).apfd, 1.0 - 3.0 / 6 + 1.0 / 6, kEps);
  EXPECT_NEAR(*scores(r[1], Ranker::optimal).apfdc, (3.75 + 1.625) / 9.5, kEps);
  for (const CycleRecord& c : r) EXPECT_EQ(*scores(c, Ranker::optimal).nrpa, 1.0);
  EXPECT_FALSE(scores(r[2], Ranker::optimal).apfd.has_value());
}

TEST(ReplayBaselines, LastFailureFirstUsesHistoryBeforeTheCycle) {
  const auto r = replay_records(small_fixture(), {});
  // c1: nothing known, input order [alpha P 1.5, beta F 0.5].
  EXPECT_NEAR(*scores(r[0], Ranker::last_failure_first).apfd, 0.25, kEps);
  EXPECT_NEAR(*scores(r[0], Ranker::last_failure_first).apfdc, 0.125, kEps);
  EXPECT_NEAR(*scores(r[0], Ranker::last_failure_first).nrpa, 0.8, kEps);
  // c2: beta failed last time; delta is new (duration 0), alpha passed in 1.5 s: [beta, delta, alpha].
  EXPECT_NEAR(*scores(r[1], Ranker::last_failure_first).apfd, 1.0 / 3, kEps);
  EXPECT_NEAR(*scores(r[1], Ranker::last_failure_first).apfdc, (3.25 + 1.125) / 9.5, kEps);
  EXPECT_NEAR(*scores(r[1], Ranker::last_failure_first).nrpa, 11.0 / 14, kEps);
  // c3: beta has one failure in its last runs, gamma has only been skipped: [beta 0.5, gamma 0.75] is optimal.
  EXPECT_NEAR(*scores(r[2], Ranker::last_failure_first).nrpa, 1.0, kEps);
}

TEST(ReplayBaselines, ShortestFirstUsesLastKnownDurationAndRunsNewTestsFirst) {
  const auto r = replay_records(small_fixture(), {});
  EXPECT_NEAR(*scores(r[0], Ranker::shortest_first).apfd, 0.25, kEps);
  // c2: delta new (0), beta 0.5, alpha 1.5: [delta F, beta P, alpha F].
  EXPECT_NEAR(*scores(r[1], Ranker::shortest_first).apfd, 0.5, kEps);
  EXPECT_NEAR(*scores(r[1], Ranker::shortest_first).apfdc, (3.75 + 1.125) / 9.5, kEps);
  EXPECT_NEAR(*scores(r[1], Ranker::shortest_first).nrpa, 13.0 / 14, kEps);
  // c3: gamma never ran (0) before beta (0.5): [gamma 0.75, beta 0.5].
  EXPECT_NEAR(*scores(r[2], Ranker::shortest_first).nrpa, 0.8, kEps);
}

TEST(ReplaySummary, MeansFollowTheMetricConventions) {
  ReplaySummary s;
  replay_records(small_fixture(), {}, &s);
  const tcp::MetricMeans& lff = s.of(Ranker::last_failure_first);
  EXPECT_NEAR(*lff.apfd(), (0.25 + 1.0 / 3) / 2, kEps);
  EXPECT_NEAR(*lff.nrpa(), (0.8 + 11.0 / 14 + 1.0) / 3, kEps);
  EXPECT_FALSE(lff.nrpa6().has_value());  // no cycle ranked 6 tests
  EXPECT_DOUBLE_EQ(*s.of(Ranker::optimal).nrpa(), 1.0);
  EXPECT_EQ(s.of(Ranker::agent).cycles(), 3u);
}

TEST(ReplayAgent, ScoredExactlyAsThePrioritizerRanksWithEarlierCyclesOnly) {
  const Dataset d = small_fixture();
  ReplayOptions options;
  options.seed = 7;
  const auto records = replay_records(d, options);

  tcp::AgentConfig config = options.agent;
  config.seed = options.seed;
  tcp::Prioritizer reference(config);
  for (std::size_t c = 0; c < d.cycles.size(); ++c) {
    const auto merged = tcp::merge_retries(d.cycles[c].results);
    std::vector<std::string> names;
    std::vector<tcp::RankedOutcome> outcomes;
    for (const auto& m : merged)
      if (!m.skipped()) {
        names.push_back(m.test);
        outcomes.push_back({m.failed(), m.duration});
      }
    std::vector<tcp::RankedOutcome> ordered;
    for (std::size_t i : reference.rank(names)) ordered.push_back(outcomes[i]);
    const tcp::CycleScores expected = tcp::score(ordered);
    const tcp::CycleScores& got = scores(records[c], Ranker::agent);
    EXPECT_EQ(got.apfd, expected.apfd) << "cycle " << c;
    EXPECT_EQ(got.apfdc, expected.apfdc) << "cycle " << c;
    EXPECT_EQ(got.nrpa, expected.nrpa) << "cycle " << c;
    reference.learn(merged);
  }
}

// A synthetic history large enough for the random baseline and the agent's sampling to matter.
Dataset synthetic(std::size_t cycles, std::size_t tests) {
  std::ostringstream csv;
  csv << "cycle,test,verdict,duration\n";
  rl::Rng rng(99);
  for (std::size_t c = 0; c < cycles; ++c)
    for (std::size_t t = 0; t < tests; ++t) {
      if (rng.uniform() < 0.2) continue;  // each cycle runs a subset
      const bool fails = rng.uniform() < (t % 7 == 0 ? 0.5 : 0.05);
      csv << "c" << c << ",t" << t << "," << (fails ? "failed" : "passed") << "," << (1 + t % 5) * 0.25 << "\n";
    }
  return parse_dataset(csv.str(), Format::csv);
}

bool same_scores(const std::vector<CycleRecord>& a, const std::vector<CycleRecord>& b, Ranker k) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto& x = scores(a[i], k);
    const auto& y = scores(b[i], k);
    if (x.apfd != y.apfd || x.apfdc != y.apfdc || x.nrpa != y.nrpa) return false;
  }
  return true;
}

TEST(ReplayDeterminism, SameSeedSameScores) {
  const Dataset d = synthetic(40, 30);
  ReplayOptions o;
  o.seed = 3;
  const auto a = replay_records(d, o);
  const auto b = replay_records(d, o);
  for (Ranker k : kRankers) EXPECT_TRUE(same_scores(a, b, k)) << to_string(k);
}

TEST(ReplayDeterminism, SeedChangesTheRandomBaselineOnly) {
  const Dataset d = synthetic(40, 30);
  ReplayOptions o1, o2;
  o1.seed = 3;
  o2.seed = 4;
  const auto a = replay_records(d, o1);
  const auto b = replay_records(d, o2);
  EXPECT_FALSE(same_scores(a, b, Ranker::random));
  for (Ranker k : {Ranker::optimal, Ranker::last_failure_first, Ranker::shortest_first})
    EXPECT_TRUE(same_scores(a, b, k)) << to_string(k);
}

TEST(ReplayAgent, LearnsToBeatRandomOnARecurringFailurePattern) {
  // Every seventh test fails half the time; a learner with history must beat a shuffle.
  ReplaySummary s;
  replay_records(synthetic(60, 30), {}, &s);
  EXPECT_GT(*s.of(Ranker::agent).apfd(), *s.of(Ranker::random).apfd());
}

TEST(ReplayJson, SummaryHasTheDocumentedSchema) {
  ReplaySummary s;
  replay_records(small_fixture(), {}, &s);
  const nlohmann::json j = summary_to_json(s);
  for (const char* key : {"cycles", "cycles_with_failures", "tests", "rows", "merged_rows", "seconds"})
    EXPECT_TRUE(j.at(key).is_number()) << key;
  for (const char* key : {"train_ms_per_cycle", "rank_ms_per_cycle"}) {
    EXPECT_TRUE(j.at(key).at("median").is_number());
    EXPECT_TRUE(j.at(key).at("p99").is_number());
  }
  for (Ranker r : kRankers) {
    const auto& m = j.at(std::string(to_string(r)));
    EXPECT_TRUE(m.at("apfd").is_number());
    EXPECT_TRUE(m.at("apfdc").is_number());
    EXPECT_TRUE(m.at("nrpa").is_number());
    EXPECT_TRUE(m.at("nrpa6").is_null());  // no cycle of 6 tests in the fixture
  }
  EXPECT_EQ(j.at("cycles"), 3);
  EXPECT_EQ(j.at("optimal").at("nrpa"), 1.0);
}

TEST(ReplayJson, CycleLineHasTheDocumentedSchema) {
  const auto r = replay_records(small_fixture(), {});
  const nlohmann::json j = cycle_to_json(r[1]);
  EXPECT_EQ(j.at("cycle"), "c2");
  EXPECT_EQ(j.at("tests"), 3);
  EXPECT_EQ(j.at("failures"), 2);
  for (Ranker k : kRankers)
    for (const char* m : {"apfd", "apfdc", "nrpa", "nrpa6"}) EXPECT_TRUE(j.at(std::string(to_string(k))).contains(m));
  EXPECT_TRUE(cycle_to_json(r[2]).at("agent").at("apfd").is_null());
}

TEST(ReplaySummary, CycleOfOnlySkippedTestsIsCountedButNotScored) {
  const Dataset d = parse_dataset(
      "cycle,test,verdict,duration\nc1,a,failed,1\nc1,b,passed,2\nc2,a,skipped,0\nc2,b,skipped,0\n"
      "c3,a,failed,1\nc3,b,passed,2\n",
      Format::csv);
  ReplaySummary s;
  const auto r = replay_records(d, {}, &s);
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[1].tests, 0u);
  EXPECT_EQ(r[1].merged, 2u);
  for (Ranker k : kRankers) EXPECT_FALSE(scores(r[1], k).nrpa.has_value());
  EXPECT_EQ(s.cycles, 3u);
  EXPECT_EQ(s.cycles_with_failures, 2u);
  // a failed in c1 and only skipped in c2, so in c3 the history baselines still put it first.
  EXPECT_DOUBLE_EQ(*scores(r[2], Ranker::last_failure_first).apfd, 0.75);
}

// Protocol check against the reference figures of issue 3 (measured by an independent implementation with
// the same protocol: history features only, retries merged). They exercise the readers, merging, the
// metrics and the baselines on real histories; the agent's own figures are not asserted here.
TEST(ReplayReference, IofrolBaselinesMatchTheIndependentImplementation) {
  ReplaySummary s;
  replay_records(read_dataset(testing::shared_file("data/tp_rl/iofrol.csv"), Format::automatic), {}, &s);
  EXPECT_EQ(s.cycles, 320u);
  EXPECT_EQ(s.cycles_with_failures, 271u);
  EXPECT_NEAR(*s.of(Ranker::optimal).apfd(), 0.7210, 5e-5);
  // The reference's last_failure_first broke ties by the last duration (0.5975); with the one duration
  // key of every rule (Prioritizer::expected_duration, the median of the last 3 runs) it is 0.5951.
  EXPECT_NEAR(*s.of(Ranker::last_failure_first).apfd(), 0.5951, 5e-5);
  EXPECT_NEAR(*s.of(Ranker::random).apfd(), 0.50, 0.03);
}

TEST(ReplayReference, CommonsBaselinesMatchTheIndependentImplementation) {
  for (const char* file : {"Commons_codec.csv", "Commons_compress.csv", "Commons_imaging.csv", "Commons_io.csv"}) {
    ReplaySummary s;
    replay_records(read_dataset(testing::shared_file(std::filesystem::path("data/tp_rl") / file), Format::tp_rl), {},
                   &s);
    EXPECT_GE(*s.of(Ranker::random).nrpa(), 0.815) << file;
    EXPECT_LE(*s.of(Ranker::random).nrpa(), 0.895) << file;
    EXPECT_GE(*s.of(Ranker::last_failure_first).nrpa(), 0.975) << file;
    EXPECT_LE(*s.of(Ranker::last_failure_first).nrpa(), 0.995) << file;
    EXPECT_DOUBLE_EQ(*s.of(Ranker::optimal).nrpa(), 1.0) << file;
  }
}

TEST(Percentile, InterpolatesBetweenClosestRanks) {
  EXPECT_EQ(util::percentile({}, 0.5), 0.0);
  EXPECT_EQ(util::percentile({4.0}, 0.99), 4.0);
  EXPECT_EQ(util::percentile({3.0, 1.0, 2.0}, 0.5), 2.0);
  EXPECT_EQ(util::percentile({1.0, 2.0, 3.0, 4.0}, 0.5), 2.5);
  std::vector<double> hundred_one;
  for (int i = 0; i <= 100; ++i) hundred_one.push_back(i);
  EXPECT_DOUBLE_EQ(util::percentile(hundred_one, 0.99), 99.0);
  EXPECT_DOUBLE_EQ(util::percentile(hundred_one, 1.0), 100.0);
}

TEST(Baselines, OptimalOrderPutsFailuresFirstThenShorter) {
  const std::vector<tcp::RankedOutcome> o{{false, 1}, {true, 3}, {false, 0.5}, {true, 2}, {false, 0.5}};
  EXPECT_EQ(optimal_order(o), (std::vector<std::size_t>{3, 1, 2, 4, 0}));
}

TEST(Baselines, RandomOrderIsASeededPermutation) {
  rl::Rng a(5), b(5);
  const auto x = random_order(50, a);
  EXPECT_EQ(x, random_order(50, b));
  std::vector<std::size_t> sorted = x;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 0; i < sorted.size(); ++i) EXPECT_EQ(sorted[i], i);
  EXPECT_TRUE(random_order(0, a).empty());
}

// A seeded history of 40 tests over 30 cycles (a few fail often), as a replay dataset.
Dataset seeded_history(std::uint64_t seed) {
  rl::Rng rng(seed);
  Dataset d;
  d.format = Format::csv;
  for (int c = 0; c < 30; ++c) {
    Cycle cycle;
    cycle.id = std::string("c").append(std::to_string(c));
    for (int i = 0; i < 40; ++i) {
      tcp::TestResult r;
      r.test = std::string("t").append(std::to_string(i));
      r.verdict = rng.uniform() < (i % 8 == 0 ? 0.5 : 0.04) ? tcp::Verdict::failed : tcp::Verdict::passed;
      r.duration = 0.1 * (1 + (i * 37) % 50);
      cycle.results.push_back(std::move(r));
    }
    d.rows += cycle.results.size();
    d.cycles.push_back(std::move(cycle));
  }
  return d;
}

TEST(ReplayLeakage, ACyclesOwnVerdictsNeverReachItsRankingOrAnEarlierOne) {
  // Invert every verdict of cycle k. If the harness ranks each cycle before learning it, the agent's
  // order of cycle k is the same permutation in both runs, so its APFD on the inverted labels follows
  // from the original one: the failing positions become the complement (their sum is n(n+1)/2 - S).
  // Any use of cycle k's labels before its ranking (or of a later cycle's before an earlier one's)
  // changes the order and breaks the identity; cycles before k must score exactly the same.
  const Dataset original = seeded_history(5);
  constexpr std::size_t k = 20;
  Dataset inverted = original;
  for (auto& r : inverted.cycles[k].results) {
    r.verdict = tcp::is_failure(r.verdict) ? tcp::Verdict::passed : tcp::Verdict::failed;
  }
  const auto a = replay_records(original, {});
  const auto b = replay_records(inverted, {});
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t c = 0; c < k; ++c) {
    for (Ranker r : kRankers) {
      EXPECT_EQ(scores(a[c], r).apfd, scores(b[c], r).apfd) << "cycle " << c << " " << to_string(r);
      EXPECT_EQ(scores(a[c], r).nrpa, scores(b[c], r).nrpa) << "cycle " << c << " " << to_string(r);
    }
  }
  const double n = static_cast<double>(a[k].tests);
  const double m = static_cast<double>(a[k].failures);
  ASSERT_GT(m, 0.0);
  ASSERT_LT(m, n);
  ASSERT_EQ(b[k].failures, a[k].tests - a[k].failures);
  for (Ranker r : {Ranker::agent, Ranker::latest_failure, Ranker::smith_rule, Ranker::last_failure_first}) {
    const double positions = n * m * (1.0 - *scores(a[k], r).apfd + 1.0 / (2.0 * n));  // sum of failing positions
    const double expected = 1.0 - (n * (n + 1.0) / 2.0 - positions) / (n * (n - m)) + 1.0 / (2.0 * n);
    EXPECT_NEAR(*scores(b[k], r).apfd, expected, 1e-9) << to_string(r) << ": cycle k's order saw its labels";
  }
  // Its labels do shape what comes after: the runs differ from cycle k + 1 on.
  bool later_differs = false;
  for (std::size_t c = k + 1; c < a.size(); ++c) later_differs = later_differs || scores(a[c], Ranker::agent).nrpa != scores(b[c], Ranker::agent).nrpa;
  EXPECT_TRUE(later_differs);
}

}  // namespace
}  // namespace qprio::replay
