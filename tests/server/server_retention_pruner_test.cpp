// RetentionPruner over a real SQLite store: at start it goes over every project and keeps the raw
// results of each one's newest N cycles only (cycle rows, histories and the model stay); it deletes in
// steps bounded by rows and by cycles, with a pause between them that stop() cuts short, until nothing
// older is left; a notified project is pruned after its next commit; a project deleted and created again
// is pruned from its own first cycle; a step that fails is retried; stop() may be called twice; and what
// it removed is counted in the metrics and logged, one line per project and pass.
// Waits are bounded only so that a broken pruner fails instead of hanging (tests/support/eventually.h).
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <optional>
#include <sstream>
#include <string>

#include "server/cache/model_cache_stats.h"
#include "server/runtime/metrics.h"
#include "server/runtime/retention_pruner.h"
#include "server/store/sqlite/connection.h"
#include "server/store/sqlite/sqlite_store.h"
#include "tests/support/captured_log.h"
#include "tests/support/eventually.h"
#include "tests/support/store_fixture.h"
#include "tests/support/temp_dir.h"

namespace qprio::server {
namespace {

using namespace std::chrono_literals;
using qprio::testing::eventually;
using qprio::testing::make_cycle;
using qprio::testing::numbered;

constexpr std::size_t kTestsPerCycle = 10;

// A pause no test waits out: the pruner is then known to sit between two steps until stop().
constexpr auto kEndlessPause = std::chrono::milliseconds(std::chrono::minutes(10));

std::string client_id(std::uint64_t c) { return numbered("c", c); }

// The value of the unlabelled sample `name` in the metrics text; -1 when there is none.
double sample(const Metrics& metrics, const std::string& name) {
  std::istringstream text(metrics.render(std::nullopt, ModelCacheStats{}, 0));
  for (std::string line; std::getline(text, line);) {
    if (line.rfind(name + " ", 0) == 0) return std::stod(line.substr(name.size() + 1));
  }
  return -1;
}

class RetentionPrunerTest : public ::testing::Test {
 protected:
  RetentionPrunerTest() : store(dir.file("qprio.db"), store_options()) {}

  static store::StoreOptions store_options() {
    store::StoreOptions o;
    o.synchronous = store::Synchronous::off;  // durability is the store tests' business
    o.busy_timeout = 10ms;                    // a locked database fails a step at once
    return o;
  }

  // Commits cycles first..last of `project` (kTestsPerCycle results each).
  void commit(const std::string& project, std::uint64_t first, std::uint64_t last) {
    for (std::uint64_t c = first; c <= last; ++c)
      ASSERT_TRUE(store.commit_cycle(make_cycle(project, client_id(c), kTestsPerCycle, c)).committed);
  }
  bool pruned(const std::string& project, std::uint64_t c) const {
    const auto found = store.cycle_results(project, client_id(c));
    return found && found->results_pruned && found->results.empty();
  }
  bool kept(const std::string& project, std::uint64_t c) const {
    const auto found = store.cycle_results(project, client_id(c));
    return found && !found->results_pruned && found->results.size() == kTestsPerCycle;
  }

  static RetentionOptions retaining(std::uint64_t n) {
    RetentionOptions options;
    options.retain_cycles = n;
    options.pause = 0ms;
    options.retry_after = std::chrono::seconds(0);  // a failed step is tried again at once
    return options;
  }

  qprio::testing::TempDir dir;
  store::SqliteStore store;
  Metrics metrics;
};

TEST_F(RetentionPrunerTest, AtStartItKeepsTheNewestCyclesOfEveryProjectAndRemovesTheOlderResults) {
  commit("a-young", 1, 3);
  commit("b-old", 1, 8);
  qprio::testing::CapturedLog log;
  RetentionPruner pruner(store, metrics, retaining(5));
  // Projects are gone over in name order, so a-young has been visited once b-old is done.
  ASSERT_TRUE(eventually([&] { return pruned("b-old", 3); }));
  pruner.stop();
  for (std::uint64_t c = 1; c <= 3; ++c) EXPECT_TRUE(pruned("b-old", c)) << c;
  for (std::uint64_t c = 4; c <= 8; ++c) EXPECT_TRUE(kept("b-old", c)) << c;
  for (std::uint64_t c = 1; c <= 3; ++c) EXPECT_TRUE(kept("a-young", c)) << c;
  // Only raw results go: the cycle rows, the histories and the model stay.
  const auto state = store.load_project_state("b-old");
  ASSERT_TRUE(state && state->model);
  EXPECT_EQ(state->model->version, 8u);
  EXPECT_EQ(state->histories.size(), kTestsPerCycle);
  EXPECT_EQ(store.cycle_results("b-old", client_id(1))->cycle.tests, kTestsPerCycle);
  // What it removed is counted and, for the start-up pass, logged.
  EXPECT_EQ(sample(metrics, "qpriod_results_pruned_total"), 3.0 * kTestsPerCycle);
  EXPECT_EQ(sample(metrics, "qpriod_cycles_pruned_total"), 3.0);
  const std::string line = log.line_with("pruned old results");
  EXPECT_NE(line.find("project=b-old"), std::string::npos) << line;
  EXPECT_NE(line.find("rows=30"), std::string::npos) << line;
  EXPECT_NE(line.find("cycles=3"), std::string::npos) << line;
  EXPECT_EQ(log.line_with("project=a-young"), "");  // nothing removed, nothing said
}

TEST_F(RetentionPrunerTest, EachStepRemovesAboutTheRowBoundThenPausesAndStopEndsThePause) {
  commit("p", 1, 6);
  RetentionOptions options = retaining(1);
  options.rows_per_step = kTestsPerCycle;  // one cycle's results reach the bound
  options.pause = kEndlessPause;
  RetentionPruner pruner(store, metrics, options);
  ASSERT_TRUE(eventually([&] { return pruned("p", 1); }));
  // The second step waits for the end of the pause, which only stop() brings.
  EXPECT_TRUE(kept("p", 2));
  pruner.stop();
  for (std::uint64_t c = 2; c <= 6; ++c) EXPECT_TRUE(kept("p", c)) << c;
  EXPECT_EQ(sample(metrics, "qpriod_results_pruned_total"), 1.0 * kTestsPerCycle);
  EXPECT_EQ(sample(metrics, "qpriod_cycles_pruned_total"), 1.0);
}

TEST_F(RetentionPrunerTest, SmallStepsGoOnUntilNothingOlderIsLeftAndAreReportedAsOne) {
  commit("p", 1, 6);
  RetentionOptions options = retaining(1);
  options.rows_per_step = kTestsPerCycle;  // five steps of one cycle each
  qprio::testing::CapturedLog log;
  RetentionPruner pruner(store, metrics, options);
  ASSERT_TRUE(eventually([&] { return pruned("p", 5); }));
  pruner.stop();
  for (std::uint64_t c = 1; c <= 5; ++c) EXPECT_TRUE(pruned("p", c)) << c;
  EXPECT_TRUE(kept("p", 6));
  EXPECT_EQ(sample(metrics, "qpriod_cycles_pruned_total"), 5.0);
  const std::string line = log.line_with("pruned old results");
  EXPECT_NE(line.find("rows=50"), std::string::npos) << line;
  EXPECT_NE(line.find("cycles=5"), std::string::npos) << line;
}

TEST_F(RetentionPrunerTest, EachStepVisitsAtMostTheCycleBound) {
  commit("p", 1, 6);
  RetentionOptions options = retaining(1);
  options.cycles_per_step = 2;
  options.pause = kEndlessPause;
  RetentionPruner pruner(store, metrics, options);
  ASSERT_TRUE(eventually([&] { return pruned("p", 2); }));
  EXPECT_TRUE(pruned("p", 1));
  EXPECT_TRUE(kept("p", 3));
  pruner.stop();
  EXPECT_EQ(sample(metrics, "qpriod_cycles_pruned_total"), 2.0);
}

TEST_F(RetentionPrunerTest, ANotifiedProjectIsPrunedAfterTheCommitThatPushedACycleOut) {
  commit("p", 1, 3);
  commit("z-backlog", 1, 5);
  RetentionPruner pruner(store, metrics, retaining(3));
  // The start-up pass visits p before z-backlog: once z-backlog is pruned, p was found within bounds.
  ASSERT_TRUE(eventually([&] { return pruned("z-backlog", 2); }));
  EXPECT_TRUE(kept("p", 1));
  commit("p", 4, 4);
  pruner.notify("p");
  EXPECT_TRUE(eventually([&] { return pruned("p", 1); }));
  pruner.stop();
  for (std::uint64_t c = 2; c <= 4; ++c) EXPECT_TRUE(kept("p", c)) << c;
  EXPECT_EQ(sample(metrics, "qpriod_cycles_pruned_total"), 3.0);
}

TEST_F(RetentionPrunerTest, AProjectDeletedAndCreatedAgainIsPrunedFromItsOwnFirstCycle) {
  commit("p", 1, 6);
  commit("q", 1, 1);  // created after p: the new p cannot be given the deleted one's id
  RetentionPruner pruner(store, metrics, retaining(2));
  ASSERT_TRUE(eventually([&] { return pruned("p", 4); }));
  // The pruner knows p's results up to seq 4 are gone; the new p's seqs start at 1 again.
  ASSERT_TRUE(store.delete_project("p"));
  commit("p", 1, 6);
  pruner.notify("p");
  EXPECT_TRUE(eventually([&] { return pruned("p", 4); }));
  pruner.stop();
  for (std::uint64_t c = 1; c <= 4; ++c) EXPECT_TRUE(pruned("p", c)) << c;
  for (std::uint64_t c = 5; c <= 6; ++c) EXPECT_TRUE(kept("p", c)) << c;
}

// The same when the deleted project was the newest one: SQLite gives the new project the deleted one's
// id (INTEGER PRIMARY KEY without AUTOINCREMENT), so only the deletion (ProjectService's delete
// listener calls forget) tells the pruner that the project it knew is gone.
TEST_F(RetentionPrunerTest, ANewestProjectDeletedAndCreatedAgainIsPrunedFromItsOwnFirstCycle) {
  commit("p", 1, 6);
  RetentionPruner pruner(store, metrics, retaining(2));
  ASSERT_TRUE(eventually([&] { return pruned("p", 4); }));
  ASSERT_TRUE(store.delete_project("p"));
  pruner.forget("p");
  commit("p", 1, 6);
  pruner.notify("p");
  EXPECT_TRUE(eventually([&] { return pruned("p", 4); }, std::chrono::seconds(2)));
  pruner.stop();
  for (std::uint64_t c = 1; c <= 4; ++c) EXPECT_TRUE(pruned("p", c)) << c;
}

TEST_F(RetentionPrunerTest, AStepThatFailsIsRetriedAndLogged) {
  commit("p", 1, 4);
  // Another connection holds the write lock: every step fails with the database busy.
  store::Connection blocker(dir.file("qprio.db"), store::ConnectionOptions{});
  blocker.exec("BEGIN IMMEDIATE");
  qprio::testing::CapturedLog log;
  RetentionPruner pruner(store, metrics, retaining(1));
  ASSERT_TRUE(log.wait_for("retention step failed"));
  EXPECT_TRUE(kept("p", 1));
  blocker.exec("ROLLBACK");
  EXPECT_TRUE(eventually([&] { return pruned("p", 3); }));
  pruner.stop();
  EXPECT_TRUE(kept("p", 4));
  EXPECT_NE(log.line_with("retention step failed").find("project=p"), std::string::npos);
}

TEST_F(RetentionPrunerTest, StopIsIdempotentAndANotificationAfterItIsHarmless) {
  commit("p", 1, 2);
  RetentionPruner pruner(store, metrics, retaining(2));
  pruner.stop();
  pruner.stop();
  commit("p", 3, 3);
  pruner.notify("p");  // nobody is left to act on it; the destructor returns all the same
  EXPECT_TRUE(kept("p", 1));
}

}  // namespace
}  // namespace qprio::server
