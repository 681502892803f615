// What only the PostgreSQL backend has: its migrations (version table, refusal of a newer or a foreign
// database, replicas starting together migrate once), the classification of its failures (server
// gone -> unavailable, and back), and two stores on one database (as two replicas) whose writers
// take the project lock and check the stored version: every cycle committed once, in order.
#include <gtest/gtest.h>
#include <libpq-fe.h>

#include <stdlib.h>

#include <atomic>
#include <string>
#include <thread>
#include <vector>

#include "schema/migrations.h"
#include "server/store/postgres/pg_migrate.h"
#include "server/store/postgres/postgres_store.h"
#include "server/store/store.h"
#include "tests/support/migrated_checkpoints.h"
#include "tests/support/store_fixture.h"

namespace qprio::store {
namespace {

using qprio::testing::make_cycle;
using qprio::testing::numbered;
using qprio::testing::PostgresCluster;
using qprio::testing::stored_cycle;
using qprio::testing::stored_schema_version;

void exec(const std::string& uri, const std::string& sql) {
  PGconn* conn = PQconnectdb(uri.c_str());
  ASSERT_EQ(PQstatus(conn), CONNECTION_OK) << PQerrorMessage(conn);
  PGresult* r = PQexec(conn, sql.c_str());
  const auto status = PQresultStatus(r);
  EXPECT_TRUE(status == PGRES_COMMAND_OK || status == PGRES_TUPLES_OK) << sql << ": " << PQerrorMessage(conn);
  PQclear(r);
  PQfinish(conn);
}

std::string scalar(const std::string& uri, const std::string& sql) {
  PGconn* conn = PQconnectdb(uri.c_str());
  PGresult* r = PQexec(conn, sql.c_str());
  std::string value = PQresultStatus(r) == PGRES_TUPLES_OK && PQntuples(r) > 0 ? PQgetvalue(r, 0, 0) : "";
  PQclear(r);
  PQfinish(conn);
  return value;
}

TEST(PostgresStore, FreshDatabaseReachesTheLatestVersionAndReopeningIsANoOp) {
  const std::string uri = PostgresCluster::shared().create_database();
  {
    PostgresStore store(uri);
    EXPECT_EQ(stored_schema_version(uri), pg::latest_postgres_schema_version());
    EXPECT_TRUE(store.shared());
    store.commit_cycle(make_cycle("alpha", "c1", 5, 1));
  }
  EXPECT_EQ(scalar(uri, "SELECT version FROM qprio_schema"), std::to_string(pg::latest_postgres_schema_version()));
  PostgresStore again(uri);
  EXPECT_EQ(stored_schema_version(uri), pg::latest_postgres_schema_version());
  EXPECT_TRUE(stored_cycle(again, "alpha", "c1").has_value());
  EXPECT_EQ(scalar(uri, "SELECT count(*) FROM qprio_schema"), "1");
}

TEST(PostgresStore, VersionTwoKeepsEveryTestsLastSeenCycle) {
  const std::string uri = PostgresCluster::shared().create_database();
  const auto& all = schema::postgres_migrations();
  ASSERT_GE(all.size(), 2u);
  {
    // A version-1 database: "a" last seen in cycle 2, "b" in cycle 1, "c" never (a history only).
    pg::PgConnection c(uri);
    pg::migrate_postgres(c, std::span(all.data(), 1));
  }
  exec(uri,
       "INSERT INTO projects (id, name, created_at) VALUES (1, 'alpha', 0);"
       "INSERT INTO tests (id, project_id, name, first_seen_seq, last_seen_seq)"
       "  VALUES (1, 1, 'a', 1, 2), (2, 1, 'b', 1, 1), (3, 1, 'c', 2, 0);"
       "INSERT INTO cycles (id, project_id, client_id, seq, content_hash, tests, failures, model_version, created_at)"
       "  VALUES (1, 1, 'c1', 1, 'h1', 2, 0, 1, 0), (2, 1, 'c2', 2, 'h2', 1, 0, 2, 0);"
       "INSERT INTO results (cycle_id, test_id, verdict, duration, flaky, runs)"
       "  VALUES (1, 1, 'passed', 1, 0, 1), (1, 2, 'passed', 1, 0, 1), (2, 1, 'failed', 1, 0, 1);"
       "INSERT INTO test_histories (test_id, history, runs, last_verdict, last_seen_seq, expected_duration, updated_at)"
       "  VALUES (1, '\\x01', 2, 'failed', 2, 1, 0), (2, '\\x02', 1, 'passed', 1, 1, 0), (3, '\\x03', 0, NULL, 2, 0, 0);"
       "INSERT INTO models (project_id, version, model_blob, hyperparameters, cycles_seen, updated_at)"
       "  VALUES (1, 2, '\\x00', '{}', 2, 0);"
       "SELECT setval(pg_get_serial_sequence('tests', 'id'), 3); SELECT setval(pg_get_serial_sequence('cycles', 'id'), 2);"
       "SELECT setval(pg_get_serial_sequence('projects', 'id'), 1);");
  PostgresStore store(uri);
  EXPECT_EQ(stored_schema_version(uri), pg::latest_postgres_schema_version());
  const auto seen = [&](const char* test) {
    const auto row = store.test_results("alpha", test, 10);
    return row ? row->test.last_seen_seq : 999;
  };
  EXPECT_EQ(seen("a"), 2u);
  EXPECT_EQ(seen("b"), 1u);
  EXPECT_EQ(seen("c"), 0u);
  EXPECT_EQ(store.recent_tests("alpha", 1), (std::vector<std::string>{"a"}));
  EXPECT_EQ(store.recent_tests("alpha", 2), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(scalar(uri, "SELECT count(*) FROM test_histories WHERE seen_seq = 0"), "3");
  const auto state = store.load_project_state("alpha");
  ASSERT_TRUE(state);
  ASSERT_EQ(state->histories.size(), 3u);
  EXPECT_EQ(state->histories[0].history, (Blob{0x01}));
  // A commit after the migration: "b" and "c" seen in cycle 3 (on their history rows), "a" as before.
  NewCycle third = make_cycle("alpha", "c3", 0, 3);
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

TEST(PostgresStore, VersionThreeAddsChangedFilesAndEvidenceToAnExistingDatabaseInPlace) {
  const std::string uri = PostgresCluster::shared().create_database();
  const auto& all = schema::postgres_migrations();
  ASSERT_GE(all.size(), 3u);
  {
    pg::PgConnection c(uri);
    pg::migrate_postgres(c, std::span(all.data(), 2));
  }
  exec(uri,
       "INSERT INTO projects (id, name, created_at) VALUES (1, 'alpha', 0);"
       "INSERT INTO tests (id, project_id, name, first_seen_seq, last_seen_seq)"
       "  VALUES (1, 1, 'a', 1, 1), (2, 1, 'Z', 1, 1), (3, 1, 'B', 1, 1);"
       "INSERT INTO cycles (id, project_id, client_id, seq, content_hash, tests, failures, model_version, created_at)"
       "  VALUES (1, 1, 'c1', 1, 'h1', 1, 0, 1, 0);"
       "INSERT INTO results (cycle_id, test_id, verdict, duration, flaky, runs) VALUES (1, 1, 'passed', 1, 0, 1);"
       "INSERT INTO test_histories (test_id, history, runs, last_verdict, last_seen_seq, expected_duration, updated_at)"
       "  VALUES (1, '\\x01', 1, 'passed', 1, 1, 0), (2, '\\x02', 1, 'passed', 1, 1, 0), (3, '\\x03', 1, 'passed', 1, 1, 0);"
       "INSERT INTO evaluations (cycle_id, apfd, apfdc, nrpa, source) VALUES (1, NULL, NULL, 1, 'model');"
       "INSERT INTO models (project_id, version, model_blob, hyperparameters, cycles_seen, updated_at)"
       "  VALUES (1, 1, '\\xabcd', '{}', 1, 0);"
       "INSERT INTO served_orders (project_id, client_id, test_order, model_version, created_at)"
       "  VALUES (1, 'c2', '[\"a\"]', 1, 5);"
       "SELECT setval(pg_get_serial_sequence('tests', 'id'), 3); SELECT setval(pg_get_serial_sequence('cycles', 'id'), 1);"
       "SELECT setval(pg_get_serial_sequence('projects', 'id'), 1);");
  PostgresStore store(uri);
  EXPECT_EQ(stored_schema_version(uri), pg::latest_postgres_schema_version());
  const auto state = store.load_project_state("alpha");
  ASSERT_TRUE(state && state->model);
  EXPECT_EQ(state->model->model_blob, (Blob{0xab, 0xcd}));
  EXPECT_TRUE(state->model->change_evidence.empty());
  // The ids a restart gave before (name order, byte-wise) became the histories' model ids.
  ASSERT_EQ(state->histories.size(), 3u);
  EXPECT_EQ(state->histories[0].test, "B");
  EXPECT_EQ(state->histories[1].test, "Z");
  EXPECT_EQ(state->histories[1].model_id, 1u);
  EXPECT_EQ(state->histories[2].test, "a");
  EXPECT_EQ(state->histories[2].model_id, 2u);
  const auto cycle = store.cycle_results("alpha", "c1");
  ASSERT_TRUE(cycle && cycle->cycle.evaluation);
  EXPECT_TRUE(cycle->changed_files.empty());
  EXPECT_FALSE(cycle->cycle.evaluation->change_moved_order);
  EXPECT_TRUE(store.find_served_order("alpha", "c2")->changed_files.empty());
  EXPECT_EQ(store.cycle_series("alpha", 10)->front().changed_files, 0u);
  EXPECT_EQ(store.pending_change("alpha")->cycle, "c2");
  auto next = make_cycle("alpha", "c2", 1, 2, 0);
  next.results[0].test = "a";
  next.histories[0].test = "a";
  next.changed_files = {"src/a.c", "src/b.c"};
  next.model.change_evidence = Blob{0x01, 0x02, 0x03};
  next.evaluation.change_moved_order = false;
  ASSERT_TRUE(store.commit_cycle(next).committed);
  EXPECT_EQ(store.cycle_results("alpha", "c2")->changed_files, next.changed_files);
  EXPECT_EQ(store.load_project_state("alpha")->model->change_evidence, (Blob{0x01, 0x02, 0x03}));
  EXPECT_EQ(stored_cycle(store, "alpha", "c2")->evaluation->change_moved_order, false);
  EXPECT_FALSE(store.pending_change("alpha"));
}

TEST(PostgresStore, VersionSevenMovesEachModelBlobToACheckpointAtTheNewestCycle) {
  const std::string uri = PostgresCluster::shared().create_database();
  const auto& all = schema::postgres_migrations();
  ASSERT_GE(all.size(), 7u);
  ASSERT_EQ(all[6].version, 7);
  {
    pg::PgConnection c(uri);
    pg::migrate_postgres(c, std::span(all.data(), 6));
  }
  // A version-6 database: "alpha" with three cycles and its model, "beta" with a model but no cycle.
  exec(uri,
       "INSERT INTO projects (id, name, created_at) VALUES (1, 'alpha', 0), (2, 'beta', 0);"
       "INSERT INTO cycles (id, project_id, client_id, seq, content_hash, tests, failures, model_version, created_at)"
       "  VALUES (1, 1, 'c1', 1, 'h1', 0, 0, 1, 0), (2, 1, 'c2', 2, 'h2', 0, 0, 2, 0), (3, 1, 'c3', 3, 'h3', 0, 0, 3, 0);"
       "INSERT INTO models (project_id, version, model_blob, hyperparameters, cycles_seen, updated_at)"
       "  VALUES (1, 3, '\\xabcdef', '{\"a\":1}', 3, 42), (2, 7, '\\x0102', '{}', 0, 43);"
       "SELECT setval(pg_get_serial_sequence('cycles', 'id'), 3);"
       "SELECT setval(pg_get_serial_sequence('projects', 'id'), 2);");
  PostgresStore store(uri);
  EXPECT_EQ(stored_schema_version(uri), pg::latest_postgres_schema_version());
  EXPECT_EQ(scalar(uri, "SELECT count(*) FROM information_schema.columns WHERE table_name = 'models'"
                        " AND column_name = 'model_blob'"),
            "0");
  EXPECT_EQ(scalar(uri, "SELECT count(*) FROM information_schema.columns WHERE table_name = 'cycles'"
                        " AND column_name = 'model_delta'"),
            "1");
  EXPECT_EQ(scalar(uri, "SELECT string_agg(project_id || ':' || encode(model_blob, 'hex') || ':' || version || ':' || seq"
                        " || ':' || updated_at, ',' ORDER BY project_id) FROM model_checkpoints"),
            "1:abcdef:3:3:42,2:0102:7:0:43");
  // Out of line like the blob it replaces (pg_attribute.attstorage 'e').
  EXPECT_EQ(scalar(uri, "SELECT attstorage FROM pg_attribute WHERE attrelid = 'model_checkpoints'::regclass"
                        " AND attname = 'model_blob'"),
            "e");
  EXPECT_EQ(scalar(uri, "SELECT attstorage FROM pg_attribute WHERE attrelid = 'cycles'::regclass AND attname = 'model_delta'"),
            "e");
  EXPECT_EQ(scalar(uri, "SELECT count(*) FROM cycles WHERE model_delta IS NOT NULL"), "0");
  qprio::testing::expect_migrated_checkpoints_load_and_take_deltas(store);
  EXPECT_EQ(scalar(uri, "SELECT count(*) FROM cycles WHERE model_delta IS NOT NULL"), "0");
}

TEST(PostgresStore, ADatabaseOfANewerQpriodIsRefusedAsWithSqlite) {
  const std::string uri = PostgresCluster::shared().create_database();
  { PostgresStore store(uri); }
  exec(uri, "UPDATE qprio_schema SET version = 999");
  try {
    PostgresStore store(uri);
    FAIL() << "a newer schema was accepted";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::schema_too_new);
    EXPECT_NE(std::string(e.what()).find("999"), std::string::npos) << e.what();
  }
}

TEST(PostgresStore, ADatabaseWithAnotherApplicationsTablesIsRefused) {
  const std::string uri = PostgresCluster::shared().create_database();
  exec(uri, "CREATE TABLE invoices (id integer)");
  try {
    PostgresStore store(uri);
    FAIL() << "a foreign database was migrated";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::not_a_database) << e.what();
  }
  EXPECT_EQ(scalar(uri, "SELECT to_regclass('projects') IS NULL"), "t");
}

TEST(PostgresStore, ReplicasStartingTogetherMigrateOnce) {
  const std::string uri = PostgresCluster::shared().create_database();
  std::atomic<int> opened{0}, failed{0};
  std::vector<std::thread> replicas;
  for (int i = 0; i < 4; ++i) {
    replicas.emplace_back([&] {
      try {
        const PostgresStore store(uri);  // migrated (or found migrated) once it is constructed
        ++opened;
      } catch (const StoreError&) {
        ++failed;
      }
    });
  }
  for (auto& t : replicas) t.join();
  EXPECT_EQ(opened.load(), 4);
  EXPECT_EQ(failed.load(), 0);
  EXPECT_EQ(scalar(uri, "SELECT count(*) FROM qprio_schema"), "1");
}

TEST(PostgresStore, AnUnreachableServerIsUnavailable) {
  // A socket directory where no server listens.
  qprio::testing::TempDir nowhere;
  try {
    PostgresStore store("postgresql://postgres@/qprio?host=" + nowhere.path().string());
    FAIL() << "connected to nothing";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::unavailable) << e.what();
  }
}

TEST(PostgresStore, ADatabaseThatDoesNotExistCannotOpen) {
  try {
    PostgresStore store(PostgresCluster::shared().uri("no_such_database"));
    FAIL() << "connected to a missing database";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::cannot_open) << e.what();
  }
}

// The password may be in the URI or, as libpq reads it, in PGPASSWORD (or ~/.pgpass); a wrong one is
// the database refusing us (cannot_open), not an outage.
TEST(PostgresStore, ThePasswordMayComeFromTheUriOrFromPgpassword) {
  const std::string uri = PostgresCluster::shared().create_database();
  const std::size_t name_at = uri.find("@/") + 2;  // postgresql://postgres@/NAME?host=...
  const std::string database = uri.substr(name_at, uri.find('?') - name_at);
  PostgresCluster::shared().add_password_role("qprio_pw", "s3cret", database);
  const std::string socket = PostgresCluster::shared().socket_dir().string();
  const std::string without = "postgresql://qprio_pw@/" + database + "?host=" + socket;
  PostgresStore with_uri("postgresql://qprio_pw:s3cret@/" + database + "?host=" + socket);
  with_uri.commit_cycle(make_cycle("alpha", "c1", 3, 1));
  ::setenv("PGPASSWORD", "s3cret", 1);
  {
    PostgresStore from_environment(without);
    EXPECT_TRUE(stored_cycle(from_environment, "alpha", "c1").has_value());
  }
  ::setenv("PGPASSWORD", "wrong", 1);
  try {
    PostgresStore refused(without);
    ADD_FAILURE() << "a wrong password was accepted";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::cannot_open) << e.what();
  }
  ::unsetenv("PGPASSWORD");
}

TEST(PostgresStore, OpenStorePicksTheBackendByTheUriScheme) {
  EXPECT_TRUE(is_postgres_uri("postgresql://u@h/db"));
  EXPECT_TRUE(is_postgres_uri("postgres://u@h/db"));
  EXPECT_FALSE(is_postgres_uri("./qprio.db"));
  EXPECT_FALSE(is_postgres_uri("/var/lib/postgresql.db"));
  EXPECT_NE(dynamic_cast<PostgresStore*>(open_store(PostgresCluster::shared().create_database()).get()), nullptr);
  EXPECT_EQ(redacted_db("postgresql://qprio:s3cret@db:5432/qprio?sslmode=require"),
            "postgresql://qprio:***@db:5432/qprio?sslmode=require");
  EXPECT_EQ(redacted_db("postgres://qprio@db/qprio"), "postgres://qprio@db/qprio");
  EXPECT_EQ(redacted_db("./q.db"), "./q.db");
}

// Two stores on one database stand for two replicas: 4 writers each post distinct cycles of one
// project. Each writer does what the daemon does: take the project lock, read the stored version,
// commit version + 1 with that base. Nothing is refused as stale and every cycle is committed once.
TEST(PostgresStore, TwoStoresOnOneDatabaseCommitEveryCycleOnceInOrder) {
  const std::string uri = PostgresCluster::shared().create_database();
  PostgresStore first(uri), second(uri);
  constexpr int kWriters = 8, kCyclesEach = 10;
  std::atomic<int> conflicts{0}, committed{0};
  std::vector<std::thread> writers;
  for (int w = 0; w < kWriters; ++w) {
    writers.emplace_back([&, w] {
      Store& store = w % 2 == 0 ? static_cast<Store&>(first) : static_cast<Store&>(second);
      for (int k = 0; k < kCyclesEach; ++k) {
        const ProjectLock lock = store.lock_project("alpha");
        const std::uint64_t base = store.model_version("alpha").value_or(0);
        auto cycle = make_cycle("alpha", numbered("w", static_cast<std::uint64_t>(w * 100 + k)), 10, base + 1);
        cycle.base_model_version = base;
        try {
          if (store.commit_cycle(cycle).committed) ++committed;
        } catch (const StoreError& e) {
          if (e.kind() == StoreErrorKind::stale_version) ++conflicts;
        }
      }
    });
  }
  for (auto& t : writers) t.join();
  EXPECT_EQ(conflicts.load(), 0);
  EXPECT_EQ(committed.load(), kWriters * kCyclesEach);
  EXPECT_EQ(first.model_version("alpha"), static_cast<std::uint64_t>(kWriters * kCyclesEach));
  const auto counts = second.list_projects().at(0);
  EXPECT_EQ(counts.cycles, static_cast<std::uint64_t>(kWriters * kCyclesEach));
  // Cycle k of the project carries model version k: commit order = version order.
  EXPECT_EQ(scalar(uri, "SELECT count(*) FROM cycles WHERE seq <> model_version"), "0");
}

// Without the lock the version check still refuses a model trained from a stale version.
TEST(PostgresStore, WithoutTheLockAStaleModelIsAConflictNotALostUpdate) {
  const std::string uri = PostgresCluster::shared().create_database();
  PostgresStore first(uri), second(uri);
  auto a = make_cycle("alpha", "a", 5, 1);
  a.base_model_version = 0;
  auto b = make_cycle("alpha", "b", 5, 1);
  b.base_model_version = 0;
  ASSERT_TRUE(first.commit_cycle(a).committed);
  try {
    second.commit_cycle(b);
    FAIL() << "a stale model was committed";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::stale_version);
  }
  EXPECT_EQ(second.model_version("alpha"), 1u);
}

}  // namespace
}  // namespace qprio::store
