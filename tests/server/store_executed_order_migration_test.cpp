// SQLite schema 10: a version-9 database keeps every evaluation row through the rebuild of the table
// whose CHECK gains 'executed', the new source is accepted and others are still refused, and cycles gain
// the executed_order column (NULL on the rows before).
#include <gtest/gtest.h>

#include <span>
#include <string>

#include "schema/migrations.h"
#include "server/store/sqlite/connection.h"
#include "server/store/sqlite/sqlite_migrate.h"
#include "server/store/sqlite/sqlite_store.h"
#include "server/store/store_error.h"
#include "tests/support/sqlite_file.h"
#include "tests/support/store_fixture.h"

namespace qprio::store {
namespace {

using qprio::testing::count_rows;
using qprio::testing::stored_cycle;
using qprio::testing::stored_schema_version;
using qprio::testing::TempDir;

TEST(StoreMigration, VersionTenKeepsEveryEvaluationAndAcceptsTheExecutedSource) {
  TempDir dir;
  const auto& all = schema::migrations();
  ASSERT_GE(all.size(), 10u);
  ASSERT_EQ(all[9].version, 10);
  {
    Connection c(dir.file("q.db"), {});
    migrate(c, std::span(all.data(), 9));
    c.exec("INSERT INTO projects (id, name, created_at) VALUES (1, 'alpha', 0);"
           "INSERT INTO cycles (id, project_id, client_id, seq, content_hash, tests, failures, model_version, created_at)"
           "  VALUES (1, 1, 'c1', 1, 'h1', 2, 1, 1, 0), (2, 1, 'c2', 2, 'h2', 2, 0, 2, 0);"
           "INSERT INTO evaluations (cycle_id, apfd, apfdc, nrpa, source, first_failure_seconds, baseline, baseline_apfd,"
           "  baseline_apfdc, baseline_nrpa, baseline_first_failure_seconds, change_moved_order)"
           "  VALUES (1, 0.75, 0.5, 0.25, 'served', 1.5, 'latest_failure', 0.5, 0.25, 0.125, 2.5, 1),"
           "         (2, NULL, NULL, 1.0, 'model', NULL, NULL, NULL, NULL, NULL, NULL, NULL);");
  }
  SqliteStore store(dir.file("q.db"));
  EXPECT_EQ(stored_schema_version(dir.file("q.db").string()), latest_schema_version());
  Connection c(dir.file("q.db"), {});
  EXPECT_EQ(count_rows(c, "SELECT count(*) FROM evaluations"), 2);
  EXPECT_EQ(count_rows(c, "SELECT count(*) FROM evaluations WHERE cycle_id = 1 AND apfd = 0.75 AND apfdc = 0.5"
                          " AND nrpa = 0.25 AND source = 'served' AND first_failure_seconds = 1.5"
                          " AND baseline = 'latest_failure' AND baseline_apfd = 0.5 AND baseline_apfdc = 0.25"
                          " AND baseline_nrpa = 0.125 AND baseline_first_failure_seconds = 2.5 AND change_moved_order = 1"),
            1);
  EXPECT_EQ(count_rows(c, "SELECT count(*) FROM evaluations WHERE cycle_id = 2 AND apfd IS NULL AND source = 'model'"), 1);
  EXPECT_EQ(count_rows(c, "SELECT count(*) FROM cycles WHERE executed_order IS NULL"), 2);
  c.exec("UPDATE evaluations SET source = 'executed' WHERE cycle_id = 2");
  EXPECT_THROW(c.exec("UPDATE evaluations SET source = 'guessed' WHERE cycle_id = 2"), StoreError);
  // The rebuilt table still cascades from its cycle.
  c.exec("DELETE FROM cycles WHERE id = 2");
  EXPECT_EQ(count_rows(c, "SELECT count(*) FROM evaluations"), 1);
  EXPECT_EQ(stored_cycle(store, "alpha", "c1")->evaluation->source, EvaluationSource::served);
}

}  // namespace
}  // namespace qprio::store
