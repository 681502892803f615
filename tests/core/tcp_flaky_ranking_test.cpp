// Does the ranker see flakiness? Prequential replay of the seeded synthetic flaky history
// (core/replay/synthetic_flaky) through the Prioritizer as it is (it learns a flaky failure as a pass),
// against the same Prioritizer fed the same cycles with every flaky mark removed (blind to flakiness:
// each failure looks real, as to a ranker that does not read retries). Scored with APFDc over the real
// failures only (a flaky failure is no fault: running it early finds nothing) and over all failures, and
// by how often a test whose failures are mostly flaky is ranked ahead of a test failing for real.
// Prints the figures (docs/agent.md).
#include <gtest/gtest.h>

#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "core/replay/synthetic_flaky.h"
#include "core/tcp/metrics.h"
#include "core/tcp/prioritizer.h"

namespace qprio::tcp {
namespace {

struct Figures {
  double real_apfdc = 0;  // mean over cycles with a real failure, real failures as the only faults
  double all_apfdc = 0;   // mean over cycles with any failure, every failure a fault
  double inversions = 0;  // share of (mostly-flaky test, real failure) pairs with the flaky one first
  int real_cycles = 0;
};

// `show_flaky`: the Prioritizer is told which failures were flaky; otherwise the marks are removed.
Figures replay(const std::vector<std::vector<TestResult>>& history, bool show_flaky) {
  Prioritizer p;
  Figures f;
  double real_sum = 0, all_sum = 0;
  int all_cycles = 0;
  std::uint64_t pairs = 0, inverted = 0;
  std::map<std::string, int> flaky_failures, failures;
  for (const auto& cycle : history) {
    std::vector<std::string> names;
    for (const auto& r : cycle) names.push_back(r.test);
    const auto ranking = p.rank(names);
    std::vector<RankedOutcome> real, all;
    std::vector<std::size_t> mostly_flaky_positions, real_failure_positions;
    for (std::size_t pos = 0; pos < ranking.size(); ++pos) {
      const TestResult& r = cycle[ranking[pos]];
      const bool failed = is_failure(r.verdict);
      real.push_back({failed && !r.flaky, r.duration});
      all.push_back({failed, r.duration});
      if (failed && !r.flaky) real_failure_positions.push_back(pos);
      const int fl = flaky_failures[r.test], fa = failures[r.test];
      if (fa > 0 && 2 * fl > fa) mostly_flaky_positions.push_back(pos);
    }
    if (auto a = apfdc(real)) {
      real_sum += *a;
      ++f.real_cycles;
      for (std::size_t real_pos : real_failure_positions)
        for (std::size_t flaky_pos : mostly_flaky_positions) {
          ++pairs;
          inverted += flaky_pos < real_pos ? 1 : 0;
        }
    }
    if (auto a = apfdc(all)) {
      all_sum += *a;
      ++all_cycles;
    }
    std::vector<TestResult> learned = cycle;
    for (auto& r : learned) {
      if (is_failure(r.verdict)) {
        ++failures[r.test];
        if (r.flaky) ++flaky_failures[r.test];
      }
      if (!show_flaky) r.flaky = false;
    }
    p.learn(merge_retries(learned));
  }
  f.real_apfdc = f.real_cycles ? real_sum / f.real_cycles : 0;
  f.all_apfdc = all_cycles ? all_sum / all_cycles : 0;
  f.inversions = pairs ? static_cast<double>(inverted) / static_cast<double>(pairs) : 0;
  return f;
}

bool same(const std::vector<std::vector<TestResult>>& a, const std::vector<std::vector<TestResult>>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t c = 0; c < a.size(); ++c) {
    if (a[c].size() != b[c].size()) return false;
    for (std::size_t i = 0; i < a[c].size(); ++i) {
      const TestResult &x = a[c][i], &y = b[c][i];
      if (x.test != y.test || x.verdict != y.verdict || x.duration != y.duration || x.flaky != y.flaky) return false;
    }
  }
  return true;
}

TEST(SyntheticFlakyHistory, IsSeededAndHoldsBothKindsOfFailure) {
  replay::SyntheticFlakyParams params;
  const auto a = replay::synthetic_flaky_history(params);
  EXPECT_TRUE(same(a, replay::synthetic_flaky_history(params)));
  params.seed = 2;
  EXPECT_FALSE(same(a, replay::synthetic_flaky_history(params)));
  ASSERT_EQ(a.size(), 300u);
  int real = 0, flaky = 0, cycles_with_real = 0;
  std::map<std::string, int> flaky_by_test;
  for (const auto& cycle : a) {
    ASSERT_EQ(cycle.size(), 200u);
    bool any_real = false;
    for (const auto& r : cycle) {
      EXPECT_FALSE(r.flaky && !is_failure(r.verdict));  // a flaky mark is a failure that passed on rerun
      if (is_failure(r.verdict)) (r.flaky ? flaky : real) += 1;
      if (r.flaky) ++flaky_by_test[r.test];
      any_real = any_real || (is_failure(r.verdict) && !r.flaky);
    }
    cycles_with_real += any_real;
  }
  EXPECT_GT(flaky, real);  // flaky failures outnumber real ones: the hard case
  EXPECT_GT(cycles_with_real, 100);
  EXPECT_NEAR(static_cast<double>(flaky_by_test.size()) / 200.0, 0.15, 0.06);
}

TEST(FlakyRanking, RealFailuresOutrankMostlyFlakyTests) {
  double blind_real = 0, aware_real = 0, blind_inv = 0, aware_inv = 0;
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    replay::SyntheticFlakyParams params;
    params.seed = seed;
    const auto history = replay::synthetic_flaky_history(params);
    const Figures blind = replay(history, false);
    const Figures aware = replay(history, true);
    std::printf("seed %llu: real-failure APFDc %.4f (flaky marks removed) / %.4f (as shipped); all-failure APFDc"
                " %.4f / %.4f; mostly-flaky ahead of a real failure %.3f / %.3f (%d cycles with a real failure)\n",
                static_cast<unsigned long long>(seed), blind.real_apfdc, aware.real_apfdc, blind.all_apfdc,
                aware.all_apfdc, blind.inversions, aware.inversions, blind.real_cycles);
    blind_real += blind.real_apfdc;
    aware_real += aware.real_apfdc;
    blind_inv += blind.inversions;
    aware_inv += aware.inversions;
  }
  std::printf("mean over 3 seeds: real-failure APFDc %.4f blind, %.4f as shipped; inversions %.3f / %.3f\n",
              blind_real / 3, aware_real / 3, blind_inv / 3, aware_inv / 3);
  // Seeing the flaky marks must rank real failures earlier, and mostly-flaky tests behind them.
  EXPECT_GT(aware_real, blind_real + 3 * 0.03);
  EXPECT_LT(aware_inv, 0.1 * 3);
  EXPECT_GT(blind_inv, 0.5 * 3);
}

}  // namespace
}  // namespace qprio::tcp
