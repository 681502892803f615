// Schema migrations and opening: fresh databases, reopening, newer and foreign files.
#include <gtest/gtest.h>

#include <fstream>
#include <vector>

#include "schema/migrations.h"
#include "server/store/sqlite/connection.h"
#include "server/store/sqlite/sqlite_migrate.h"
#include "server/store/sqlite/sqlite_store.h"
#include "tests/support/sqlite_file.h"
#include "tests/support/store_fixture.h"

namespace qprio::store {
namespace {

using qprio::testing::count_rows;
using qprio::testing::create_project;
using qprio::testing::stored_cycle;
using qprio::testing::stored_schema_version;
using qprio::testing::TempDir;

TEST(StoreMigration, FreshDatabaseReachesLatestVersion) {
  TempDir dir;
  SqliteStore store(dir.file("q.db"));
  EXPECT_EQ(stored_schema_version(dir.file("q.db").string()), latest_schema_version());
  EXPECT_GE(latest_schema_version(), 1);

  Connection c(dir.file("q.db"), {});
  EXPECT_EQ(c.pragma_int("user_version"), latest_schema_version());
  EXPECT_EQ(c.pragma_int("application_id"), kApplicationId);
  for (const char* table : {"projects", "tests", "cycles", "results", "test_histories", "models", "model_checkpoints",
                            "served_orders", "evaluations"}) {
    EXPECT_EQ(count_rows(c, std::string("SELECT count(*) FROM sqlite_schema WHERE type='table' AND name='") + table + "'"), 1)
        << table;
  }
}

TEST(StoreMigration, ConnectionUsesWalForeignKeysAndFullSync) {
  TempDir dir;
  SqliteStore store(dir.file("q.db"));
  Connection c(dir.file("q.db"), {});
  auto mode = c.prepare("PRAGMA journal_mode");
  ASSERT_TRUE(mode.step());
  EXPECT_EQ(mode.column_text(0), "wal");
  EXPECT_EQ(c.pragma_int("foreign_keys"), 1);
  EXPECT_EQ(c.pragma_int("synchronous"), 2);  // FULL
}

TEST(StoreMigration, ReopeningIsANoOp) {
  TempDir dir;
  {
    SqliteStore store(dir.file("q.db"));
    create_project(store, "alpha");
  }
  Connection c(dir.file("q.db"), {});
  const auto report = migrate(c);
  EXPECT_EQ(report.from_version, latest_schema_version());
  EXPECT_EQ(report.to_version, latest_schema_version());
  EXPECT_EQ(count_rows(c, "SELECT count(*) FROM projects"), 1);
  SqliteStore again(dir.file("q.db"));
  EXPECT_TRUE(again.project_exists("alpha"));
}

TEST(StoreMigration, NewerDatabaseIsRefusedWithClearMessage) {
  TempDir dir;
  { SqliteStore store(dir.file("q.db")); }
  {
    Connection c(dir.file("q.db"), {});
    c.exec("PRAGMA user_version=" + std::to_string(latest_schema_version() + 5));
  }
  try {
    SqliteStore store(dir.file("q.db"));
    FAIL() << "a newer database was accepted";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::schema_too_new);
    const std::string message = e.what();
    EXPECT_NE(message.find("schema version " + std::to_string(latest_schema_version() + 5)), std::string::npos) << message;
    EXPECT_NE(message.find("newer qpriod"), std::string::npos) << message;
    EXPECT_NE(message.find("q.db"), std::string::npos) << message;
  }
  // Refusing must not have touched it.
  Connection c(dir.file("q.db"), {});
  EXPECT_EQ(c.pragma_int("user_version"), latest_schema_version() + 5);
}

TEST(StoreMigration, GarbageFileIsNotADatabase) {
  TempDir dir;
  {
    std::ofstream out(dir.file("garbage.db"), std::ios::binary);
    for (int i = 0; i < 4096; ++i) out.put(static_cast<char>((i * 37 + 11) & 0xff));
  }
  try {
    SqliteStore store(dir.file("garbage.db"));
    FAIL() << "a garbage file was accepted";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::not_a_database);
    const std::string message = e.what();
    EXPECT_NE(message.find("garbage.db"), std::string::npos) << message;
    EXPECT_NE(message.find("is not a SQLite database"), std::string::npos) << message;
  }
}

TEST(StoreMigration, ForeignSqliteDatabaseIsRefused) {
  TempDir dir;
  {
    Connection c(dir.file("other.db"), {});
    c.exec("CREATE TABLE invoices (id INTEGER PRIMARY KEY, amount REAL)");
  }
  try {
    SqliteStore store(dir.file("other.db"));
    FAIL() << "another application's database was accepted";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::not_a_database);
    EXPECT_NE(std::string(e.what()).find("another application"), std::string::npos) << e.what();
  }
}

TEST(StoreMigration, MissingDirectoryCannotOpen) {
  TempDir dir;
  try {
    SqliteStore store(dir.file("no/such/dir/q.db"));
    FAIL() << "opened a database in a missing directory";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::cannot_open);
    EXPECT_NE(std::string(e.what()).find("no/such/dir/q.db"), std::string::npos) << e.what();
  }
}

TEST(StoreMigration, FailingMigrationLeavesPreviousVersionIntact) {
  TempDir dir;
  const std::vector<schema::Migration> migrations = {
      {1, "001_one", "CREATE TABLE one (x INTEGER);"},
      {2, "002_broken", "CREATE TABLE two (y INTEGER); INSERT INTO missing_table VALUES (1);"},
  };
  Connection c(dir.file("q.db"), {});
  try {
    migrate(c, migrations);
    FAIL() << "a broken migration succeeded";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("002_broken"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("missing_table"), std::string::npos) << e.what();
  }
  EXPECT_EQ(c.pragma_int("user_version"), 1);
  EXPECT_EQ(count_rows(c, "SELECT count(*) FROM sqlite_schema WHERE name='one'"), 1);
  EXPECT_EQ(count_rows(c, "SELECT count(*) FROM sqlite_schema WHERE name='two'"), 0);
}

TEST(StoreMigration, VersionTwoKeepsResultsAndDeletesStillCascade) {
  TempDir dir;
  const auto& all = schema::migrations();
  ASSERT_GE(all.size(), 2u);
  {
    // A version-1 database with one cycle of two results, written the way version 1 wrote it.
    Connection c(dir.file("q.db"), {});
    migrate(c, std::span(all.data(), 1));
    c.exec("INSERT INTO projects (id, name, created_at) VALUES (1, 'alpha', 0);"
           "INSERT INTO tests (id, project_id, name, first_seen_seq, last_seen_seq) VALUES (1, 1, 'a', 1, 1), (2, 1, 'b', 1, 1);"
           "INSERT INTO cycles (id, project_id, client_id, seq, content_hash, tests, failures, model_version, created_at)"
           "  VALUES (1, 1, 'c1', 1, 'h', 2, 1, 1, 0);"
           "INSERT INTO results (cycle_id, test_id, verdict, duration, flaky, runs)"
           "  VALUES (1, 1, 'passed', 0.5, 0, 1), (1, 2, 'failed', 1.5, 1, 2);");
  }
  SqliteStore store(dir.file("q.db"));
  EXPECT_EQ(stored_schema_version(dir.file("q.db").string()), latest_schema_version());
  Connection c(dir.file("q.db"), {});
  EXPECT_EQ(count_rows(c, "SELECT count(*) FROM results"), 2);
  EXPECT_EQ(count_rows(c, "SELECT count(*) FROM results WHERE test_id = 2 AND verdict = 'failed' AND flaky = 1 AND runs = 2"), 1);
  EXPECT_EQ(count_rows(c, "SELECT count(*) FROM sqlite_schema WHERE name = 'results_by_test'"), 0);
  EXPECT_EQ(count_rows(c, "SELECT count(*) FROM pragma_foreign_key_check"), 0);
  EXPECT_TRUE(store.delete_project("alpha"));
  EXPECT_EQ(count_rows(c, "SELECT count(*) FROM results"), 0);
  EXPECT_EQ(count_rows(c, "SELECT count(*) FROM tests"), 0);
}

TEST(StoreMigration, VersionThreeRenamesKeepTheModelBlobAndTheHistories) {
  TempDir dir;
  const auto& all = schema::migrations();
  ASSERT_GE(all.size(), 3u);
  {
    // A version-2 database with a committed model and one test's history.
    Connection c(dir.file("q.db"), {});
    migrate(c, std::span(all.data(), 2));
    c.exec("INSERT INTO projects (id, name, created_at) VALUES (1, 'alpha', 0);"
           "INSERT INTO tests (id, project_id, name, first_seen_seq, last_seen_seq) VALUES (1, 1, 'a', 1, 1);"
           "INSERT INTO cycles (id, project_id, client_id, seq, content_hash, tests, failures, model_version, created_at)"
           "  VALUES (1, 1, 'c1', 1, 'h', 1, 0, 1, 0);"
           "INSERT INTO test_features (test_id, history, runs, last_verdict, last_seen_seq, expected_duration, updated_at)"
           "  VALUES (1, x'0102', 1, 'passed', 1, 0.25, 0);"
           "INSERT INTO models (project_id, version, q_table, hyperparameters, cycles_seen, updated_at)"
           "  VALUES (1, 1, x'deadbeef', '{}', 1, 0);");
  }
  SqliteStore store(dir.file("q.db"));
  EXPECT_EQ(stored_schema_version(dir.file("q.db").string()), latest_schema_version());
  const auto state = store.load_project_state("alpha");
  ASSERT_TRUE(state);
  ASSERT_TRUE(state->model);
  EXPECT_EQ(state->model->model_blob, (Blob{0xde, 0xad, 0xbe, 0xef}));
  ASSERT_EQ(state->histories.size(), 1u);
  EXPECT_EQ(state->histories[0].history, (Blob{0x01, 0x02}));
  EXPECT_DOUBLE_EQ(state->histories[0].expected_duration, 0.25);
  Connection c(dir.file("q.db"), {});
  EXPECT_EQ(count_rows(c, "SELECT count(*) FROM sqlite_schema WHERE name = 'test_features'"), 0);
  EXPECT_EQ(count_rows(c, "SELECT count(*) FROM pragma_table_info('models') WHERE name = 'q_table'"), 0);
  EXPECT_TRUE(store.delete_project("alpha"));  // the renamed table still cascades from its project
  EXPECT_EQ(count_rows(c, "SELECT count(*) FROM test_histories"), 0);
}

TEST(StoreMigration, VersionFourAddsShadowBaselineColumnsAndKeepsOldEvaluations) {
  TempDir dir;
  const auto& all = schema::migrations();
  ASSERT_GE(all.size(), 4u);
  {
    Connection c(dir.file("q.db"), {});
    migrate(c, std::span(all.data(), 3));
    c.exec("INSERT INTO projects (id, name, created_at) VALUES (1, 'alpha', 0);"
           "INSERT INTO cycles (id, project_id, client_id, seq, content_hash, tests, failures, model_version, created_at)"
           "  VALUES (1, 1, 'c1', 1, 'h', 2, 1, 1, 0);"
           "INSERT INTO evaluations (cycle_id, apfd, apfdc, nrpa, source) VALUES (1, 0.75, 0.5, 0.9, 'model');");
  }
  SqliteStore store(dir.file("q.db"));
  EXPECT_EQ(stored_schema_version(dir.file("q.db").string()), latest_schema_version());
  const auto rows = store.evaluations("alpha", 10);
  ASSERT_TRUE(rows);
  ASSERT_EQ(rows->size(), 1u);
  const Evaluation& e = rows->front().evaluation;
  EXPECT_EQ(e.apfd, 0.75);
  EXPECT_EQ(e.apfdc, 0.5);
  EXPECT_FALSE(e.baseline);  // scored before the baseline existed: no made-up figure
  EXPECT_FALSE(e.first_failure_seconds);
  const auto summary = store.project_summary("alpha");
  ASSERT_TRUE(summary);
  EXPECT_EQ(summary->evaluation.mean_apfdc, 0.5);
  EXPECT_FALSE(summary->evaluation.mean_baseline_apfdc);
}

TEST(StoreMigration, VersionSevenKeepsEveryTestsLastSeenCycle) {
  TempDir dir;
  const auto& all = schema::migrations();
  ASSERT_GE(all.size(), 7u);
  {
    // A version-6 database: "a" last seen in cycle 2, "b" in cycle 1, "c" never (a history only).
    Connection c(dir.file("q.db"), {});
    migrate(c, std::span(all.data(), 6));
    c.exec("INSERT INTO projects (id, name, created_at) VALUES (1, 'alpha', 0);"
           "INSERT INTO tests (id, project_id, name, first_seen_seq, last_seen_seq)"
           "  VALUES (1, 1, 'a', 1, 2), (2, 1, 'b', 1, 1), (3, 1, 'c', 2, 0);"
           "INSERT INTO cycles (id, project_id, client_id, seq, content_hash, tests, failures, model_version, created_at)"
           "  VALUES (1, 1, 'c1', 1, 'h1', 2, 0, 1, 0), (2, 1, 'c2', 2, 'h2', 1, 0, 2, 0);"
           "INSERT INTO results (cycle_id, test_id, verdict, duration, flaky, runs)"
           "  VALUES (1, 1, 'passed', 1, 0, 1), (1, 2, 'passed', 1, 0, 1), (2, 1, 'failed', 1, 0, 1);"
           "INSERT INTO test_histories (test_id, history, runs, last_verdict, last_seen_seq, expected_duration, updated_at)"
           "  VALUES (1, x'01', 2, 'failed', 2, 1, 0), (2, x'02', 1, 'passed', 1, 1, 0), (3, x'03', 0, NULL, 2, 0, 0);"
           "INSERT INTO models (project_id, version, model_blob, hyperparameters, cycles_seen, updated_at)"
           "  VALUES (1, 2, x'00', '{}', 2, 0);");
  }
  SqliteStore store(dir.file("q.db"));
  EXPECT_EQ(stored_schema_version(dir.file("q.db").string()), latest_schema_version());
  const auto seen = [&](const char* test) {
    const auto row = store.test_results("alpha", test, 10);
    return row ? row->test.last_seen_seq : 999;
  };
  EXPECT_EQ(seen("a"), 2u);
  EXPECT_EQ(seen("b"), 1u);
  EXPECT_EQ(seen("c"), 0u);
  EXPECT_EQ(store.recent_tests("alpha", 1), (std::vector<std::string>{"a"}));
  EXPECT_EQ(store.recent_tests("alpha", 2), (std::vector<std::string>{"a", "b"}));
  {
    Connection c(dir.file("q.db"), {});
    EXPECT_EQ(count_rows(c, "SELECT count(*) FROM test_histories WHERE seen_seq = 0"), 3);
  }
  // A commit after the migration: "b" and "c" seen in cycle 3 (on their history rows), "a" as before.
  NewCycle third = qprio::testing::make_cycle("alpha", "c3", 0, 3);
  for (const char* name : {"b", "c"}) {
    third.results.push_back(ResultRecord{name, tcp::Verdict::passed, 1.0, false, 1, std::nullopt});
    third.histories.push_back(TestHistoryRecord{name, Blob{0x09}, 1, tcp::Verdict::passed, 1.0, 0});
  }
  third.tests = 2;
  ASSERT_TRUE(store.commit_cycle(third).committed);
  EXPECT_EQ(seen("a"), 2u);
  EXPECT_EQ(seen("b"), 3u);
  EXPECT_EQ(seen("c"), 3u);
  EXPECT_EQ(store.recent_tests("alpha", 1), (std::vector<std::string>{"b", "c"}));
}

TEST(StoreMigration, EmbeddedMigrationsAreContiguousFromOne) {
  const auto& all = schema::migrations();
  ASSERT_FALSE(all.empty());
  for (std::size_t i = 0; i < all.size(); ++i) EXPECT_EQ(all[i].version, static_cast<int>(i) + 1) << all[i].name;
}


TEST(StoreMigration, VersionEightAddsChangedFilesAndEvidenceToAnExistingDatabaseInPlace) {
  TempDir dir;
  const auto& all = schema::migrations();
  ASSERT_GE(all.size(), 8u);
  {
    // A version-7 database with a committed model, a served order and an evaluated cycle.
    Connection c(dir.file("q.db"), {});
    migrate(c, std::span(all.data(), 7));
    c.exec("INSERT INTO projects (id, name, created_at) VALUES (1, 'alpha', 0);"
           "INSERT INTO tests (id, project_id, name, first_seen_seq, last_seen_seq)"
           "  VALUES (1, 1, 'a', 1, 1), (2, 1, 'Z', 1, 1), (3, 1, 'B', 1, 1);"
           "INSERT INTO cycles (id, project_id, client_id, seq, content_hash, tests, failures, model_version, created_at)"
           "  VALUES (1, 1, 'c1', 1, 'h1', 1, 0, 1, 0);"
           "INSERT INTO results (cycle_id, test_id, verdict, duration, flaky, runs) VALUES (1, 1, 'passed', 1, 0, 1);"
           "INSERT INTO test_histories (test_id, history, runs, last_verdict, last_seen_seq, expected_duration, updated_at)"
           "  VALUES (1, x'01', 1, 'passed', 1, 1, 0), (2, x'02', 1, 'passed', 1, 1, 0), (3, x'03', 1, 'passed', 1, 1, 0);"
           "INSERT INTO evaluations (cycle_id, apfd, apfdc, nrpa, source) VALUES (1, NULL, NULL, 1, 'model');"
           "INSERT INTO models (project_id, version, model_blob, hyperparameters, cycles_seen, updated_at)"
           "  VALUES (1, 1, x'abcd', '{}', 1, 0);"
           "INSERT INTO served_orders (project_id, client_id, test_order, model_version, created_at)"
           "  VALUES (1, 'c2', '[\"a\"]', 1, 5);");
  }
  SqliteStore store(dir.file("q.db"));
  EXPECT_EQ(stored_schema_version(dir.file("q.db").string()), latest_schema_version());
  // The old rows read as "no changes, no evidence" and keep everything they held.
  const auto state = store.load_project_state("alpha");
  ASSERT_TRUE(state && state->model);
  EXPECT_EQ(state->model->model_blob, (Blob{0xab, 0xcd}));
  EXPECT_TRUE(state->model->change_evidence.empty());
  // The ids a restart gave before (name order, byte-wise) became the histories' model ids.
  ASSERT_EQ(state->histories.size(), 3u);
  EXPECT_EQ(state->histories[0].test, "B");
  EXPECT_EQ(state->histories[0].model_id, 0u);
  EXPECT_EQ(state->histories[1].test, "Z");
  EXPECT_EQ(state->histories[1].model_id, 1u);
  EXPECT_EQ(state->histories[2].test, "a");
  EXPECT_EQ(state->histories[2].model_id, 2u);
  const auto cycle = store.cycle_results("alpha", "c1");
  ASSERT_TRUE(cycle);
  EXPECT_TRUE(cycle->changed_files.empty());
  ASSERT_TRUE(cycle->cycle.evaluation);
  EXPECT_FALSE(cycle->cycle.evaluation->change_moved_order);
  const auto served = store.find_served_order("alpha", "c2");
  ASSERT_TRUE(served);
  EXPECT_EQ(served->order, (std::vector<std::string>{"a"}));
  EXPECT_TRUE(served->changed_files.empty());
  const auto series = store.cycle_series("alpha", 10);
  ASSERT_TRUE(series && series->size() == 1);
  EXPECT_EQ(series->front().changed_files, 0u);
  const auto pending = store.pending_change("alpha");
  ASSERT_TRUE(pending);
  EXPECT_EQ(pending->cycle, "c2");
  // And a commit after the migration writes the new columns.
  auto next = qprio::testing::make_cycle("alpha", "c2", 1, 2, 0);
  next.results[0].test = "a";
  next.histories[0].test = "a";
  next.changed_files = {"src/a.c", "src/b.c"};
  next.model.change_evidence = Blob{0x01, 0x02, 0x03};
  next.evaluation.change_moved_order = true;
  ASSERT_TRUE(store.commit_cycle(next).committed);
  EXPECT_EQ(store.cycle_results("alpha", "c2")->changed_files, next.changed_files);
  EXPECT_EQ(store.load_project_state("alpha")->model->change_evidence, (Blob{0x01, 0x02, 0x03}));
  EXPECT_EQ(stored_cycle(store, "alpha", "c2")->evaluation->change_moved_order, true);
  EXPECT_FALSE(store.pending_change("alpha"));
}

}  // namespace
}  // namespace qprio::store
