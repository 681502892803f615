// The store's maintenance on both backends (a real SQLite file, a real PostgreSQL database): retention steps (bounded, oldest first, only beyond
// the newest N cycles, nothing else touched), the retained history a repair replays, the version-
// checked replacement of a model and its histories, and the database size that cannot be read.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "server/store/sqlite/sqlite_store.h"
#include "server/store/store.h"
#include "tests/support/store_fixture.h"

namespace qprio::store {
namespace {

using qprio::testing::make_cycle;
using qprio::testing::numbered;
using qprio::testing::StoreContract;
using qprio::testing::TempDir;

void commit_cycles(Store& store, const std::string& project, int count, std::size_t tests = 10) {
  for (int c = 1; c <= count; ++c) {
    auto cycle = make_cycle(project, numbered("c", static_cast<std::uint64_t>(c)), tests, static_cast<std::uint64_t>(c));
    ASSERT_TRUE(store.commit_cycle(cycle).committed);
  }
}

std::size_t results_of(const Store& store, const std::string& project, int c) {
  return store.cycle_results(project, numbered("c", static_cast<std::uint64_t>(c)))->results.size();
}

class StoreRetention : public qprio::testing::StoreContract {};
INSTANTIATE_STORE_CONTRACT(StoreRetention);

TEST_P(StoreRetention, PrunesOnlyCyclesOlderThanTheNewestN) {
  const auto opened = open();
  Store& store = *opened;
  commit_cycles(store, "p", 12);
  const PruneStep step = store.prune_results("p", 5, 0, 1'000'000, 1000);
  EXPECT_TRUE(step.done);
  EXPECT_EQ(step.rows, 70u);
  EXPECT_EQ(step.cycles, 7u);
  EXPECT_EQ(step.through_seq, 7u);
  for (int c = 1; c <= 7; ++c) {
    const auto found = store.cycle_results("p", numbered("c", static_cast<std::uint64_t>(c)));
    ASSERT_TRUE(found);
    EXPECT_TRUE(found->results.empty());
    EXPECT_TRUE(found->results_pruned);
    EXPECT_EQ(found->cycle.tests, 10u);  // the cycle row and its evaluation stay
    EXPECT_TRUE(found->cycle.evaluation.has_value());
  }
  for (int c = 8; c <= 12; ++c) EXPECT_EQ(results_of(store, "p", c), 10u) << c;
  EXPECT_FALSE(store.cycle_results("p", "c12")->results_pruned);
  // Histories and the model are untouched.
  const auto state = store.load_project_state("p");
  ASSERT_TRUE(state && state->model);
  EXPECT_EQ(state->model->version, 12u);
  EXPECT_EQ(state->histories.size(), 10u);
  // Nothing left: a second pass deletes nothing.
  const PruneStep again = store.prune_results("p", 5, 0, 1'000'000, 1000);
  EXPECT_EQ(again.rows, 0u);
  EXPECT_EQ(again.cycles, 0u);
  EXPECT_TRUE(again.done);
}

TEST_P(StoreRetention, EachStepIsBoundedByRowsAndByCycles) {
  const auto opened = open();
  Store& store = *opened;
  commit_cycles(store, "p", 10);
  // 25 rows per step: three cycles of 10 (the one that reaches the bound finishes).
  PruneStep step = store.prune_results("p", 2, 0, 25, 1000);
  EXPECT_EQ(step.rows, 30u);
  EXPECT_EQ(step.through_seq, 3u);
  EXPECT_FALSE(step.done);
  step = store.prune_results("p", 2, step.through_seq, 1'000'000, 2);
  EXPECT_EQ(step.cycles, 2u);
  EXPECT_EQ(step.through_seq, 5u);
  EXPECT_FALSE(step.done);
  step = store.prune_results("p", 2, step.through_seq, 1'000'000, 1000);
  EXPECT_EQ(step.cycles, 3u);
  EXPECT_EQ(step.through_seq, 8u);
  EXPECT_TRUE(step.done);
  EXPECT_EQ(results_of(store, "p", 8), 0u);
  EXPECT_EQ(results_of(store, "p", 9), 10u);
}

TEST_P(StoreRetention, OtherProjectsAndYoungProjectsAreLeftAlone) {
  const auto opened = open();
  Store& store = *opened;
  commit_cycles(store, "old", 6);
  commit_cycles(store, "young", 3);
  EXPECT_EQ(store.prune_results("young", 3, 0, 1000, 1000).rows, 0u);
  EXPECT_EQ(store.prune_results("old", 3, 0, 1000, 1000).rows, 30u);
  for (int c = 1; c <= 3; ++c) EXPECT_EQ(results_of(store, "young", c), 10u);
  EXPECT_EQ(store.prune_results("missing", 3, 0, 1000, 1000).project_id, 0);
  EXPECT_THROW(store.prune_results("old", 0, 0, 1000, 1000), StoreError);
  EXPECT_EQ(store.project_names(), (std::vector<std::string>{"old", "young"}));
}

TEST_P(StoreRetention, RetainedHistoryHoldsOnlyCyclesWithResultsOldestFirst) {
  const auto opened = open();
  Store& store = *opened;
  commit_cycles(store, "p", 6, 4);
  store.prune_results("p", 2, 0, 1000, 1000);
  std::vector<std::string> seen;
  const auto history = store.for_each_retained_cycle("p", [&](const CycleResults& cycle) {
    seen.push_back(cycle.cycle.client_id);
    EXPECT_EQ(cycle.results.size(), 4u);
    EXPECT_TRUE(std::is_sorted(cycle.results.begin(), cycle.results.end(),
                               [](const ResultRecord& a, const ResultRecord& b) { return a.test < b.test; }));
  });
  ASSERT_TRUE(history);
  EXPECT_EQ(seen, (std::vector<std::string>{"c5", "c6"}));
  EXPECT_EQ(history->cycles_without_results, 4u);
  EXPECT_EQ(history->model_version, 6u);
  EXPECT_FALSE(store.for_each_retained_cycle("missing", [](const CycleResults&) {}));
}

TEST_P(StoreRetention, ReplacingTheModelChecksTheVersionAndReplacesEveryHistory) {
  const auto opened = open();
  Store& store = *opened;
  commit_cycles(store, "p", 3, 5);
  ModelRecord model;
  model.version = 4;
  model.model_blob = Blob(8, 0x42);
  model.cycles_seen = 3;
  TestHistoryRecord history;
  history.test = qprio::testing::test_name(1);
  history.history = Blob(4, 0x24);
  history.runs = 3;
  history.last_seen_seq = 3;
  EXPECT_FALSE(store.replace_model_and_histories("p", 2, model, {history}));  // stale: nothing written
  EXPECT_EQ(store.load_project_state("p")->model->version, 3u);
  ASSERT_TRUE(store.replace_model_and_histories("p", 3, model, {history}));
  const auto state = store.load_project_state("p");
  ASSERT_TRUE(state && state->model);
  EXPECT_EQ(state->model->version, 4u);
  EXPECT_EQ(state->model->model_blob, model.model_blob);
  ASSERT_EQ(state->histories.size(), 1u);
  EXPECT_EQ(state->histories[0].history, history.history);
  EXPECT_EQ(state->histories[0].last_seen_seq, 3u);
  history.test = "no-such-test";
  model.version = 5;
  EXPECT_THROW(store.replace_model_and_histories("p", 4, model, {history}), StoreError);
  EXPECT_EQ(store.load_project_state("p")->model->version, 4u);  // rolled back
}

// SQLite only: a file that vanished under the daemon.
TEST(StoreDatabaseSize, AMissingDatabaseFileIsAnErrorNotZero) {
  TempDir dir;
  SqliteStore store(dir.file("q.db"));
  commit_cycles(store, "p", 1);
  EXPECT_GT(store.database_size().main_bytes, 0u);
  std::filesystem::remove(dir.file("q.db"));
  try {
    store.database_size();
    FAIL() << "no error for a missing database file";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::io);
    EXPECT_NE(std::string(e.what()).find("q.db"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace qprio::store
