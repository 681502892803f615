// ctest-label: slow
// The change-aware headline claims of docs/agent.md, replayed with defaults and seed 1 on the shipped
// histories that carry changed files (../shared/data/changes): on the pull-request history (spark) APFD
// of at least 0.85 and above every baseline, own_file_changed included; on the branch history
// (middleman) within 0.002 of the best baseline and at least 0.962. Figures only; never wall-clock time.
#include <gtest/gtest.h>

#include <algorithm>

#include "core/replay/dataset.h"
#include "core/replay/replay.h"
#include "tests/support/paths.h"

namespace qprio::replay {
namespace {

ReplaySummary replay_changes(const char* name) {
  return replay(read_dataset(testing::shared_file(std::filesystem::path("data/changes") / name), Format::automatic),
                ReplayOptions{});
}

double best_baseline_apfd(const ReplaySummary& s) {
  double best = 0.0;
  for (Ranker r : kRankers)
    if (r != Ranker::agent && r != Ranker::optimal) best = std::max(best, s.of(r).apfd().value_or(0.0));
  return best;
}

TEST(ReplayChangesHeadline, SparkAboveEveryBaselineAndAtLeast085) {
  const ReplaySummary s = replay_changes("spark.jsonl.gz");
  EXPECT_EQ(s.cycles_with_failures, 177u);
  const double agent = *s.of(Ranker::agent).apfd();
  EXPECT_GE(agent, 0.85);
  EXPECT_GT(agent, best_baseline_apfd(s));
  EXPECT_GT(s.recall[static_cast<std::size_t>(Ranker::agent)][0],
            s.recall[static_cast<std::size_t>(Ranker::latest_failure)][0]);
}

TEST(ReplayChangesHeadline, MiddlemanLevelWithTheBestBaseline) {
  const ReplaySummary s = replay_changes("middleman.jsonl.gz");
  const double agent = *s.of(Ranker::agent).apfd();
  EXPECT_GE(agent, best_baseline_apfd(s) - 0.002);
  EXPECT_GE(agent, 0.962);
}

}  // namespace
}  // namespace qprio::replay
