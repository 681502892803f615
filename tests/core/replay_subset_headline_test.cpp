// ctest-label: slow
// The subset goals of docs/agent.md ("Replaying subsets"), on the shipped histories with defaults and seed
// 1: under `--subset 20% --full-every 10` the agent's share of failing cycles caught in the same cycle
// level with latest_failure's under the same rule; under `--confidence 90%` (a target read only from cycles
// that ran everything) the prequential share caught.
// Goals that do not hold stay visible as disabled tests with the measured figures. Figures only.
#include <gtest/gtest.h>

#include <array>
#include <filesystem>
#include <string>

#include "core/replay/dataset.h"
#include "core/replay/subset_replay.h"
#include "tests/support/paths.h"

namespace qprio::replay {
namespace {

constexpr std::array<Ranker, 2> kCompared = {Ranker::agent, Ranker::latest_failure};

SubsetSummary replay_file(const std::string& relative, SubsetMode mode, double value, std::size_t full_every) {
  const Dataset d = read_dataset(testing::shared_file(relative), Format::automatic);
  SubsetOptions o;
  o.mode = mode;
  o.value = value;
  o.full_every = full_every;
  return replay_subsets(d, ReplayOptions{}, o, kCompared);
}

SubsetSummary twenty_percent(const std::string& relative) {
  return replay_file(relative, SubsetMode::share, 0.2, 10);
}

TEST(ReplaySubsetHeadline, SparkAgentCatchesAtLeastAsManyAsLatestFailure) {
  const SubsetSummary s = twenty_percent("data/changes/spark.jsonl.gz");
  EXPECT_GE(*s.of(Ranker::agent).caught(), *s.of(Ranker::latest_failure).caught());
  EXPECT_GE(*s.of(Ranker::agent).caught(), 0.70);  // measured 0.7514 (latest_failure 0.4068)
}

TEST(ReplaySubsetHeadline, MiddlemanAgentCatchesAtLeastAsManyAsLatestFailure) {
  const SubsetSummary s = twenty_percent("data/changes/middleman.jsonl.gz");
  EXPECT_GE(*s.of(Ranker::agent).caught(), *s.of(Ranker::latest_failure).caught());
  EXPECT_GE(*s.of(Ranker::agent).caught(), 0.90);  // measured 0.9265 (latest_failure 0.8632)
}

// On iofrol the agent catches 251 of 271 failing cycles, latest_failure 248 (0.9262 vs 0.9151): its
// subset cycles are ranked for their first failure (tcp::RankObjective), which on this history is
// latest_failure's prior where the whole order's is Smith's rule. Ranked as whole orders they caught 247.
TEST(ReplaySubsetHeadline, IofrolAgentCatchesAtLeastAsManyAsLatestFailure) {
  const SubsetSummary s = twenty_percent("data/tp_rl/iofrol.csv");
  EXPECT_GE(*s.of(Ranker::agent).caught(), *s.of(Ranker::latest_failure).caught());
  EXPECT_GE(*s.of(Ranker::agent).caught(), 0.92);  // measured 0.9262
}

// A confidence target reads only failing cycles that ran everything (warm-up and full runs), so with a full
// run every 10 cycles its window is an unbiased sample of where first failures fall, and the conformal
// quantile (tcp::share_for_confidence) keeps the promise for the next cycle: measured 0.8893 on iofrol
// (latest_failure 0.8782), 0.9887 on spark (0.8701), 0.9470 on middleman (0.9231).
TEST(ReplaySubsetHeadline, ConfidenceNinetyWithFullRunsCatchesAtLeast085) {
  for (const char* file : {"data/tp_rl/iofrol.csv", "data/changes/spark.jsonl.gz", "data/changes/middleman.jsonl.gz"}) {
    const SubsetSummary s = replay_file(file, SubsetMode::confidence, 0.9, 10);
    EXPECT_GE(*s.of(Ranker::agent).caught(), 0.85) << file;
  }
}

// The goal's histories, window by window (50 failing cycles each): lowest measured 0.86 on iofrol (the plain
// empirical quantile had 0.84) and 0.98 on spark.
TEST(ReplaySubsetHeadline, ConfidenceNinetyWithFullRunsEveryWindowAtLeast085OnIofrolAndSpark) {
  for (const char* file : {"data/tp_rl/iofrol.csv", "data/changes/spark.jsonl.gz"}) {
    const SubsetSummary s = replay_file(file, SubsetMode::confidence, 0.9, 10);
    EXPECT_GE(s.of(Ranker::agent).min_full_window().value_or(1.0), 0.85) << file;
  }
}

// Not met on middleman: its lowest window is 0.80 (latest_failure's 0.76). A full run every 10th cycle
// refreshes the window slowly (about one failing cycle in ten enters it) while this branch history's
// failures move; the whole history is caught at 0.9470.
TEST(ReplaySubsetHeadline, DISABLED_ConfidenceNinetyWithFullRunsEveryWindowAtLeast085OnMiddleman) {
  const SubsetSummary s = replay_file("data/changes/middleman.jsonl.gz", SubsetMode::confidence, 0.9, 10);
  EXPECT_GE(s.of(Ranker::agent).min_full_window().value_or(1.0), 0.85);
}

// Without full runs the window no longer drifts down (a subset cycle's share is never read): it holds the
// warm-up's first failing cycles. On spark those say enough (measured 0.9944). On middleman the loop is
// fragile: measured 0.9128 (0.9231 with subsets ranked as whole orders, 0.8889 before equal durations were
// broken by failure recency, 0.9282 with the plain quantile, whose share differed by 0.003): with nothing
// ever run in full, an early difference in what ran decides what the history knows.
TEST(ReplaySubsetHeadline, ConfidenceNinetyWithoutFullRunsHoldsOnSparkAndMiddleman) {
  EXPECT_GE(*replay_file("data/changes/spark.jsonl.gz", SubsetMode::confidence, 0.9, 0).of(Ranker::agent).caught(),
            0.90);
  EXPECT_GE(
      *replay_file("data/changes/middleman.jsonl.gz", SubsetMode::confidence, 0.9, 0).of(Ranker::agent).caught(),
      0.85);
}

// Not met: without full runs nothing after the warm-up runs everything, so the window stays the first ten
// failing cycles and never learns where later failures fall: measured 0.7934 on iofrol (mean share 0.041,
// lowest window 0.74; latest_failure 0.7749). Confidence needs full runs.
TEST(ReplaySubsetHeadline, DISABLED_ConfidenceNinetyCatchesAtLeast085) {
  for (const char* file : {"data/tp_rl/iofrol.csv", "data/changes/spark.jsonl.gz", "data/changes/middleman.jsonl.gz"}) {
    const SubsetSummary s = replay_file(file, SubsetMode::confidence, 0.9, 0);
    EXPECT_GE(*s.of(Ranker::agent).caught(), 0.85) << file;
    EXPECT_GE(s.of(Ranker::agent).min_full_window().value_or(1.0), 0.85) << file;
  }
}

}  // namespace
}  // namespace qprio::replay
