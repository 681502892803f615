// The headline claims of docs/agent.md, replayed on the shipped histories with defaults and seed 1:
// APFDc above every baseline on iofrol, level with the best baseline on the rare-failure Commons histories,
// Commons NRPA kept. Figures only; never wall-clock time.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "core/replay/dataset.h"
#include "core/replay/replay.h"
#include "tests/support/paths.h"

namespace qprio::replay {
namespace {

ReplaySummary replay_file(const std::string& name) {
  const Dataset d = read_dataset(testing::shared_file(std::filesystem::path("data/tp_rl") / name), Format::automatic);
  return replay(d, ReplayOptions{});
}

// iofrol is the longest replay: done once for the tests that read it.
const ReplaySummary& iofrol() {
  static const ReplaySummary summary = replay_file("iofrol.csv");
  return summary;
}

// A uniformly random order's expected APFD and APFDc are exactly 0.5 (each failing test's share of the
// time before it is half the rest on average); the seeded `random` baseline is one noisy draw of it (on
// Commons_io's 9 failing cycles seeds move it between 0.45 and 0.55), so the claims are made against its
// expectation rather than against a lucky seed.
constexpr double kRandomOrderExpectation = 0.5;

// The best APFDc of the history rules, and of a random order's expectation.
double best_baseline_apfdc(const ReplaySummary& s) {
  double best = kRandomOrderExpectation;
  for (Ranker r : kRankers) {
    if (r != Ranker::agent && r != Ranker::optimal && r != Ranker::random) {
      best = std::max(best, s.of(r).apfdc().value_or(0.0));
    }
  }
  return best;
}

TEST(ReplayHeadline, IofrolApfdcAboveEveryBaseline) {
  const ReplaySummary& s = iofrol();
  const double agent = *s.of(Ranker::agent).apfdc();
  for (Ranker r : kRankers) {
    if (r != Ranker::agent && r != Ranker::optimal) {
      EXPECT_GT(agent, *s.of(r).apfdc()) << to_string(r);
    }
  }
  EXPECT_GE(agent, 0.62);
}

TEST(ReplayHeadline, RareFailureCommonsLevelWithTheBestBaseline) {
  for (const char* file : {"Commons_compress.csv", "Commons_io.csv"}) {
    const ReplaySummary s = replay_file(file);
    EXPECT_GE(*s.of(Ranker::agent).apfdc(), best_baseline_apfdc(s) - 0.002) << file;
  }
}

TEST(ReplayHeadline, CommonsNrpaKept) {
  for (const char* file : {"Commons_codec.csv", "Commons_compress.csv", "Commons_imaging.csv", "Commons_io.csv"})
    EXPECT_GE(*replay_file(file).of(Ranker::agent).nrpa(), 0.98) << file;
}

// Where the agent stands on the unit-cost APFD of iofrol: it optimises APFDc, whose order (Smith's rule:
// failure odds per second) puts short tests earlier than the unit-cost APFD wants, so its APFD, 0.5862,
// stays below last_failure_first's 0.5951 and the 0.61 once aimed at (docs/agent.md, "Limitations").
// Pinned, so a change that moves either figure says so here.
TEST(ReplayHeadline, IofrolApfdBelowLastFailureFirst) {
  const ReplaySummary& s = iofrol();
  EXPECT_NEAR(*s.of(Ranker::agent).apfd(), 0.58616, 1e-5);
  EXPECT_NEAR(*s.of(Ranker::last_failure_first).apfd(), 0.59508, 1e-5);
  EXPECT_LT(*s.of(Ranker::agent).apfd(), *s.of(Ranker::last_failure_first).apfd());
}

}  // namespace
}  // namespace qprio::replay
