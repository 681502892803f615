// Copying a whole database across backends: SQLite -> PostgreSQL -> SQLite gives back every row of
// every table (projects, cycles, results, histories, model checkpoints and the cycles' model deltas,
// evaluations, detection points with whether the cycle ran everything,
// served orders, revision disagreements) with its ids, the copy answers the Store reads as the
// source does, and a copy never merges into a database that already holds projects.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "server/store/copy.h"
#include "server/store/store.h"
#include "tests/support/store_fixture.h"

namespace qprio::store {
namespace {

using qprio::testing::create_project;
using qprio::testing::make_cycle;
using qprio::testing::numbered;
using qprio::testing::PostgresCluster;
using qprio::testing::stored_cycle;
using qprio::testing::TempDir;

class CollectingSink final : public RowSink {
 public:
  void row(const TableSpec& table, Row row) override { rows.emplace_back(std::string(table.name), std::move(row)); }
  std::vector<std::pair<std::string, Row>> rows;
};

std::vector<std::pair<std::string, Row>> all_rows(const std::string& db) {
  CollectingSink sink;
  open_store(db)->export_rows(sink);
  return sink.rows;
}

// Two projects with what the daemon writes: cycles with flaky results and revisions (so revision
// disagreements), detection points, served orders, pruned results, a project without cycles.
void fill(Store& store) {
  for (int c = 1; c <= 12; ++c) {
    auto cycle = make_cycle("alpha", numbered("a", static_cast<std::uint64_t>(c)), 30 + static_cast<std::size_t>(c),
                            static_cast<std::uint64_t>(c), static_cast<std::size_t>(2 + c % 3));
    cycle.revision = numbered("rev", static_cast<std::uint64_t>(c / 2));
    for (std::size_t i = 0; i < cycle.results.size(); ++i) cycle.results[i].runs_before = c - 1;
    DetectionPoints points;
    points.cycle_seconds = 12.5 + c;
    points.qprio = {0.125, 0.5};
    points.baseline = {0.25, 0.75};
    points.optimal = {0.0625, 0.1};
    points.ran_everything = c % 5 != 0;  // a5 and a10 ran a subset (schema 11 / PostgreSQL 6)
    cycle.evaluation.detection = points;
    cycle.evaluation.first_failure_seconds = 1.0 / 3.0;
    cycle.evaluation.baseline = BaselineEvaluation{"latest_failure", OrderScores{0.5, 0.25, 0.8, 3.5}};
    // Changed files, change evidence (every other cycle: the others keep the stored blob) and whether the
    // changes moved the order (none on cycles without changes).
    if (c % 3 != 0) {
      cycle.changed_files = {"src/common.c", numbered("src/f", static_cast<std::uint64_t>(c)) + "/\xc3\xa9.c"};
      cycle.evaluation.change_moved_order = c % 2 == 0;
    }
    if (c % 2 == 0) cycle.model.change_evidence = Blob(40, static_cast<std::uint8_t>(c));
    // Model deltas (schema 12 / PostgreSQL 7) on two cycles of every four, checkpoints on the others:
    // a9's checkpoint superseded a7's and a8's deltas, a10's checkpoint stands with a11's and a12's after it.
    if (c % 4 == 3 || c % 4 == 0) cycle.model_delta = Blob(24 + static_cast<std::size_t>(c), static_cast<std::uint8_t>(0xd0 + c));
    // The order some cycles ran in (schema 10 / PostgreSQL 5), scored as "executed".
    if (c % 4 == 1) {
      cycle.executed_order = {cycle.results.back().test, cycle.results.front().test};
      cycle.evaluation.source = EvaluationSource::executed;
    }
    ASSERT_TRUE(store.commit_cycle(cycle).committed);
  }
  for (int c = 1; c <= 3; ++c) {
    ASSERT_TRUE(store.commit_cycle(make_cycle("beta", numbered("b", static_cast<std::uint64_t>(c)), 5,
                                              static_cast<std::uint64_t>(c), 0))
                    .committed);
  }
  store.save_served_order("alpha", "a13", std::vector<std::string>{"suite.Test2", "suite.Test1", "ünïcode \"quoted\""}, 12,
                          std::vector<std::string>{"src/a.c", "docs/ü.md"});
  create_project(store, "empty");
  store.prune_results("alpha", 5, 0, 1'000'000, 1000);
}

TEST(StoreCopy, SqliteToPostgresToSqliteGivesBackEveryRow) {
  TempDir dir;
  const std::string source = dir.file("source.db").string();
  fill(*open_store(source));
  const std::string postgres = PostgresCluster::shared().create_database();
  const std::string back = dir.file("back.db").string();

  const CopyReport there = copy_database(source, postgres);
  EXPECT_EQ(there.projects(), 3u);
  EXPECT_EQ(there.cycles(), 15u);
  const CopyReport home = copy_database(postgres, back);
  EXPECT_EQ(home.rows, there.rows);

  const auto original = all_rows(source);
  ASSERT_GT(original.size(), 400u);
  EXPECT_TRUE(original == all_rows(postgres)) << "PostgreSQL's rows differ from the source's";
  EXPECT_TRUE(original == all_rows(back)) << "the round trip's rows differ from the source's";

  // And the copies answer as the source does.
  const auto a = open_store(source), b = open_store(postgres);
  EXPECT_EQ(a->load_project_state("alpha")->model->model_blob, b->load_project_state("alpha")->model->model_blob);
  // The model loads alike: the same checkpoint and the same deltas after it, on both copies.
  for (const std::string& copy : {postgres, back}) {
    SCOPED_TRACE(copy);
    const auto want = a->load_project_state("alpha"), got = open_store(copy)->load_project_state("alpha");
    ASSERT_TRUE(want && want->model && got && got->model);
    EXPECT_EQ(got->model->version, want->model->version);
    EXPECT_EQ(got->model->model_blob, want->model->model_blob);
    EXPECT_EQ(got->model->checkpoint_version, want->model->checkpoint_version);
    EXPECT_EQ(got->model->checkpoint_seq, want->model->checkpoint_seq);
    EXPECT_EQ(got->model->hyperparameters, want->model->hyperparameters);
    EXPECT_EQ(got->model->cycles_seen, want->model->cycles_seen);
    ASSERT_EQ(got->model_log.size(), want->model_log.size());
    for (std::size_t i = 0; i < want->model_log.size(); ++i) {
      EXPECT_EQ(got->model_log[i].seq, want->model_log[i].seq) << i;
      EXPECT_EQ(got->model_log[i].model_version, want->model_log[i].model_version) << i;
      EXPECT_EQ(got->model_log[i].delta, want->model_log[i].delta) << i;
    }
  }
  {
    const auto state = b->load_project_state("alpha");
    EXPECT_EQ(state->model->checkpoint_seq, 10u);
    EXPECT_EQ(state->model->model_blob, make_cycle("alpha", "a10", 40, 10).model.model_blob);
    ASSERT_EQ(state->model_log.size(), 2u);
    EXPECT_EQ(state->model_log[0].seq, 11u);
    EXPECT_EQ(state->model_log[1].delta, Blob(36, 0xdc));
  }
  EXPECT_EQ(a->flaky_tests("alpha", 100)->size(), b->flaky_tests("alpha", 100)->size());
  EXPECT_EQ(a->find_served_order("alpha", "a13")->order, b->find_served_order("alpha", "a13")->order);
  EXPECT_EQ(a->detections("alpha", 100)->size(), b->detections("alpha", 100)->size());
  EXPECT_TRUE(b->cycle_results("alpha", "a1")->results_pruned);
  EXPECT_EQ(a->load_project_state("alpha")->model->change_evidence, b->load_project_state("alpha")->model->change_evidence);
  EXPECT_FALSE(b->load_project_state("alpha")->model->change_evidence.empty());
  EXPECT_EQ(b->cycle_results("alpha", "a1")->changed_files, a->cycle_results("alpha", "a1")->changed_files);
  EXPECT_EQ(b->cycle_results("alpha", "a1")->changed_files.size(), 2u);
  EXPECT_EQ(b->find_served_order("alpha", "a13")->changed_files, (std::vector<std::string>{"src/a.c", "docs/ü.md"}));
  EXPECT_EQ(b->cycle_series("alpha", 100)->front().changed_files, 2u);
  EXPECT_EQ(stored_cycle(*b, "alpha", "a2")->evaluation->change_moved_order, true);
  EXPECT_EQ(stored_cycle(*open_store(back), "alpha", "a1")->evaluation->change_moved_order, false);
  EXPECT_EQ(b->cycle_results("alpha", "a5")->executed_order, a->cycle_results("alpha", "a5")->executed_order);
  EXPECT_EQ(open_store(back)->cycle_results("alpha", "a5")->executed_order.size(), 2u);
  EXPECT_EQ(stored_cycle(*open_store(back), "alpha", "a5")->evaluation->source, EvaluationSource::executed);
  EXPECT_TRUE(b->cycle_results("alpha", "a6")->executed_order.empty());
  // ran_everything is carried (the rows compare equal above, 0/1 on both sides): the subset read skips the
  // cycles that ran a subset on every copy alike.
  const auto complete = a->subset_cycles("alpha", 100);
  ASSERT_TRUE(complete);
  EXPECT_EQ(complete->size(), b->subset_cycles("alpha", 100)->size());
  EXPECT_EQ(complete->size(), open_store(back)->subset_cycles("alpha", 100)->size());
  EXPECT_EQ(complete->size(), 10u);  // the twelve failing cycles but a5 and a10
  // New commits on the copy get fresh ids (the sequences moved past the copied rows).
  EXPECT_TRUE(b->commit_cycle(make_cycle("gamma", "g1", 5, 1)).committed);
  EXPECT_TRUE(b->commit_cycle(make_cycle("alpha", "a13", 5, 13)).committed);
}

TEST(StoreCopy, ADestinationWithProjectsIsRefusedAndLeftAsItWas) {
  TempDir dir;
  const std::string source = dir.file("source.db").string();
  fill(*open_store(source));
  const std::string postgres = PostgresCluster::shared().create_database();
  open_store(postgres)->commit_cycle(make_cycle("other", "o1", 3, 1));
  for (const std::string& to : {postgres, source}) {
    try {
      copy_database(dir.file("x.db").string(), to);
      ADD_FAILURE() << "copied into a database with projects";
    } catch (const StoreError& e) {
      EXPECT_EQ(e.kind(), StoreErrorKind::invalid_argument) << e.what();
    }
  }
  EXPECT_EQ(open_store(postgres)->project_names(), std::vector<std::string>{"other"});
  EXPECT_THROW(copy_database(source, source), StoreError);
}

}  // namespace
}  // namespace qprio::store
