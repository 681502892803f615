// Helpers for the storage tests: synthetic cycles, and StoreContract, the fixture of the store's
// contract suites, which run every test against both backends (INSTANTIATE_STORE_CONTRACT): a SQLite
// file in a fresh temporary directory, or a fresh database in the test process's PostgreSQL cluster.
// Not thread-safe to share a fixture between tests; the builders are pure functions.
#pragma once

#include <gtest/gtest.h>
#include <libpq-fe.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <map>
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

#include "server/store/sqlite/connection.h"
#include "server/store/records.h"
#include "server/store/store.h"
#include "tests/support/postgres_cluster.h"
#include "tests/support/temp_dir.h"

namespace qprio::testing {

// Names are built by appending: "literal" + std::to_string(...) trips GCC 12's false -Wrestrict.
inline std::string numbered(std::string_view prefix, std::uint64_t i) {
  std::string name(prefix);
  name.append(std::to_string(i));
  return name;
}
inline std::string test_name(std::size_t i) { return numbered("suite.Test", i); }

// A cycle of `n` tests where every `fail_every`-th test fails (0: none), its features and model
// carrying recognisable bytes so round trips can be checked exactly.
inline store::NewCycle make_cycle(const std::string& project, const std::string& client_id, std::size_t n,
                                  std::uint64_t model_version, std::size_t fail_every = 3) {
  store::NewCycle c;
  c.project = project;
  c.client_id = client_id;
  c.content_hash = "hash-" + client_id;
  c.tests = static_cast<std::uint32_t>(n);
  for (std::size_t i = 0; i < n; ++i) {
    store::ResultRecord r;
    r.test = test_name(i);
    const bool failed = fail_every != 0 && i % fail_every == 0;
    r.verdict = failed ? tcp::Verdict::failed : tcp::Verdict::passed;
    r.duration = 0.5 + static_cast<double>(i) * 0.01;
    r.flaky = (i % 7 == 0);
    r.runs = r.flaky ? 2 : 1;
    if (failed) ++c.failures;
    c.results.push_back(r);

    store::TestHistoryRecord f;
    f.test = r.test;
    f.history = store::Blob(16, static_cast<std::uint8_t>((i + model_version) & 0xff));
    f.runs = model_version;
    f.last_verdict = r.verdict;
    f.expected_duration = r.duration;
    c.histories.push_back(std::move(f));
  }
  c.model.version = model_version;
  c.model.model_blob = store::Blob(256, static_cast<std::uint8_t>(model_version & 0xff));
  c.model.hyperparameters = R"({"alpha":0.5,"gamma":0.9,"epsilon":0.1})";
  c.model.cycles_seen = model_version;
  if (c.failures > 0) {
    c.evaluation.apfd = 0.75;
    c.evaluation.apfdc = 0.7;
  }
  c.evaluation.nrpa = 0.9;
  c.evaluation.source = store::EvaluationSource::model;
  return c;
}

// The stored cycle without its results (Store::cycle_results' cycle); empty when the project or the cycle
// is unknown.
inline std::optional<store::StoredCycle> stored_cycle(const store::Store& store, std::string_view project,
                                                      std::string_view client_id) {
  auto found = store.cycle_results(project, client_id);
  if (!found) return std::nullopt;
  return std::move(found->cycle);
}

// A project without cycles, as an empty PUT .../settings leaves one.
inline void create_project(store::Store& store, std::string_view project) { store.save_project_settings(project, {}); }

// The schema version the database at `db` was migrated to, read with SQL of the test's own: SQLite's
// PRAGMA user_version, PostgreSQL's qprio_schema row; -1 when it cannot be read.
inline int stored_schema_version(const std::string& db) {
  if (!store::is_postgres_uri(db)) {
    store::ConnectionOptions options;
    options.read_only = true;
    store::Connection c(db, options);
    return static_cast<int>(c.pragma_int("user_version"));
  }
  PGconn* conn = PQconnectdb(db.c_str());
  PGresult* r = PQexec(conn, "SELECT version FROM qprio_schema");
  const int version = PQresultStatus(r) == PGRES_TUPLES_OK && PQntuples(r) == 1 ? std::stoi(PQgetvalue(r, 0, 0)) : -1;
  PQclear(r);
  PQfinish(conn);
  return version;
}

enum class Backend { sqlite, postgres };

inline std::string backend_label(const ::testing::TestParamInfo<Backend>& info) {
  return info.param == Backend::sqlite ? "sqlite" : "postgres";
}

// A test of the Store interface that holds for every backend.
class StoreContract : public ::testing::TestWithParam<Backend> {
 protected:
  void SetUp() override {
    db_ = GetParam() == Backend::sqlite ? dir_.file("q.db").string() : PostgresCluster::shared().create_database();
  }

  // The test's database, opened (and migrated); every call opens the same database again.
  std::unique_ptr<store::Store> open(store::StoreOptions options = {}) const { return store::open_store(db_, options); }
  const std::string& db() const noexcept { return db_; }

  // Row counts of `tables`, read through a connection of the test's own, independent of the store.
  std::map<std::string, std::int64_t> row_counts(const std::vector<std::string>& tables) const {
    std::map<std::string, std::int64_t> counts;
    if (GetParam() == Backend::sqlite) {
      store::ConnectionOptions options;
      options.read_only = true;
      store::Connection c(db_, options);
      for (const auto& table : tables) {
        auto s = c.prepare("SELECT count(*) FROM " + table);
        s.step();
        counts[table] = s.column_int(0);
      }
      return counts;
    }
    PGconn* conn = PQconnectdb(db_.c_str());
    for (const auto& table : tables) {
      PGresult* r = PQexec(conn, ("SELECT count(*) FROM " + table).c_str());
      counts[table] = PQresultStatus(r) == PGRES_TUPLES_OK ? std::stoll(PQgetvalue(r, 0, 0)) : -1;
      PQclear(r);
    }
    PQfinish(conn);
    return counts;
  }

  // The first column of the first row `sql` answers, as an integer, read through a connection of the
  // test's own, independent of the store; -1 when the query fails or answers nothing.
  std::int64_t query_int(const std::string& sql) const {
    if (GetParam() == Backend::sqlite) {
      store::ConnectionOptions options;
      options.read_only = true;
      store::Connection c(db_, options);
      auto s = c.prepare(sql);
      return s.step() ? s.column_int(0) : -1;
    }
    PGconn* conn = PQconnectdb(db_.c_str());
    PGresult* r = PQexec(conn, sql.c_str());
    const std::int64_t value =
        PQresultStatus(r) == PGRES_TUPLES_OK && PQntuples(r) > 0 && !PQgetisnull(r, 0, 0) ? std::stoll(PQgetvalue(r, 0, 0)) : -1;
    PQclear(r);
    PQfinish(conn);
    return value;
  }

  // Runs `sql` (statements the two dialects spell alike) through a connection of the test's own: the
  // damage a test does behind the store's back. Fails the test when the server refuses it.
  void exec_sql(const std::string& sql) const {
    if (GetParam() == Backend::sqlite) {
      store::Connection c(db_, {});
      c.exec(sql);
      return;
    }
    PGconn* conn = PQconnectdb(db_.c_str());
    PGresult* r = PQexec(conn, sql.c_str());
    const auto status = PQresultStatus(r);
    EXPECT_TRUE(status == PGRES_COMMAND_OK || status == PGRES_TUPLES_OK) << sql << ": " << PQerrorMessage(conn);
    PQclear(r);
    PQfinish(conn);
  }

  TempDir dir_;
  std::string db_;
};

#define INSTANTIATE_STORE_CONTRACT(suite)                                                                         \
  INSTANTIATE_TEST_SUITE_P(Backends, suite,                                                                       \
                           ::testing::Values(::qprio::testing::Backend::sqlite, ::qprio::testing::Backend::postgres), \
                           ::qprio::testing::backend_label)

}  // namespace qprio::testing
