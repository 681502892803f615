// SQLite schema 11: a version-10 database keeps every detection row, each now saying it ran everything
// (ran_everything = 1: nothing before could say otherwise), the column refuses values other than 0 and 1,
// and the subset read skips a failing cycle whose row says a subset ran.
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
using qprio::testing::stored_schema_version;
using qprio::testing::TempDir;

TEST(StoreMigration, VersionElevenKeepsEveryDetectionRowAsRanEverything) {
  TempDir dir;
  const auto& all = schema::migrations();
  ASSERT_GE(all.size(), 11u);
  ASSERT_EQ(all[10].version, 11);
  {
    Connection c(dir.file("q.db"), {});
    migrate(c, std::span(all.data(), 10));
    c.exec("INSERT INTO projects (id, name, created_at) VALUES (1, 'alpha', 0);"
           "INSERT INTO cycles (id, project_id, client_id, seq, content_hash, tests, failures, model_version, created_at)"
           "  VALUES (1, 1, 'c1', 1, 'h1', 2, 1, 1, 0), (2, 1, 'c2', 2, 'h2', 2, 1, 2, 0);"
           "INSERT INTO cycle_detections (cycle_id, cycle_seconds, qprio, baseline, optimal)"
           "  VALUES (1, 3.5, '[0.25]', '[0.5]', '[0.125]'), (2, 4.0, '[0.75]', '[0.5]', '[0.25]');");
  }
  SqliteStore store(dir.file("q.db"));
  EXPECT_EQ(stored_schema_version(dir.file("q.db").string()), latest_schema_version());
  Connection c(dir.file("q.db"), {});
  EXPECT_EQ(count_rows(c, "SELECT count(*) FROM cycle_detections WHERE ran_everything = 1"), 2);
  EXPECT_EQ(count_rows(c, "SELECT count(*) FROM cycle_detections WHERE cycle_id = 1 AND cycle_seconds = 3.5"
                          " AND qprio = '[0.25]' AND baseline = '[0.5]' AND optimal = '[0.125]'"),
            1);
  EXPECT_EQ(store.subset_cycles("alpha", 50)->size(), 2u);
  EXPECT_THROW(c.exec("UPDATE cycle_detections SET ran_everything = 2 WHERE cycle_id = 1"), StoreError);
  c.exec("UPDATE cycle_detections SET ran_everything = 0 WHERE cycle_id = 2");
  const auto complete = store.subset_cycles("alpha", 50);
  ASSERT_EQ(complete->size(), 1u);
  EXPECT_DOUBLE_EQ(complete->front().cycle_seconds, 3.5);
}

}  // namespace
}  // namespace qprio::store
