// SQLite schema 12: a version-11 database's model blobs become checkpoints as of each project's newest
// cycle (0 without cycles) with their version and time, models loses its model_blob column, cycles gains
// model_delta (NULL on the old rows), the next load has an empty model_log, and commits after the
// migration write deltas and checkpoints.
#include <gtest/gtest.h>

#include <span>
#include <string>

#include "schema/migrations.h"
#include "server/store/sqlite/connection.h"
#include "server/store/sqlite/sqlite_migrate.h"
#include "server/store/sqlite/sqlite_store.h"
#include "tests/support/sqlite_file.h"
#include "tests/support/migrated_checkpoints.h"
#include "tests/support/store_fixture.h"

namespace qprio::store {
namespace {

using qprio::testing::count_rows;
using qprio::testing::make_cycle;
using qprio::testing::stored_schema_version;
using qprio::testing::TempDir;

TEST(StoreMigration, VersionTwelveMovesEachModelBlobToACheckpointAtTheNewestCycle) {
  TempDir dir;
  const auto& all = schema::migrations();
  ASSERT_GE(all.size(), 12u);
  ASSERT_EQ(all[11].version, 12);
  {
    // A version-11 database: "alpha" with three cycles and its model, "beta" with a model but no cycle.
    Connection c(dir.file("q.db"), {});
    migrate(c, std::span(all.data(), 11));
    c.exec("INSERT INTO projects (id, name, created_at) VALUES (1, 'alpha', 0), (2, 'beta', 0);"
           "INSERT INTO cycles (id, project_id, client_id, seq, content_hash, tests, failures, model_version, created_at)"
           "  VALUES (1, 1, 'c1', 1, 'h1', 0, 0, 1, 0), (2, 1, 'c2', 2, 'h2', 0, 0, 2, 0), (3, 1, 'c3', 3, 'h3', 0, 0, 3, 0);"
           "INSERT INTO models (project_id, version, model_blob, hyperparameters, cycles_seen, updated_at)"
           "  VALUES (1, 3, x'abcdef', '{\"a\":1}', 3, 42), (2, 7, x'0102', '{}', 0, 43);");
  }
  SqliteStore store(dir.file("q.db"));
  EXPECT_EQ(stored_schema_version(dir.file("q.db").string()), latest_schema_version());
  {
    Connection c(dir.file("q.db"), {});
    EXPECT_EQ(count_rows(c, "SELECT count(*) FROM pragma_table_info('models') WHERE name = 'model_blob'"), 0);
    EXPECT_EQ(count_rows(c, "SELECT count(*) FROM pragma_table_info('cycles') WHERE name = 'model_delta'"), 1);
    EXPECT_EQ(count_rows(c, "SELECT count(*) FROM model_checkpoints"), 2);
    EXPECT_EQ(count_rows(c, "SELECT count(*) FROM model_checkpoints WHERE project_id = 1 AND model_blob = x'abcdef'"
                            " AND version = 3 AND seq = 3 AND updated_at = 42"),
              1);
    EXPECT_EQ(count_rows(c, "SELECT count(*) FROM model_checkpoints WHERE project_id = 2 AND model_blob = x'0102'"
                            " AND version = 7 AND seq = 0 AND updated_at = 43"),
              1);
    EXPECT_EQ(count_rows(c, "SELECT count(*) FROM cycles WHERE model_delta IS NOT NULL"), 0);
    EXPECT_EQ(count_rows(c, "SELECT count(*) FROM pragma_foreign_key_check"), 0);
  }
  qprio::testing::expect_migrated_checkpoints_load_and_take_deltas(store);
  EXPECT_TRUE(store.delete_project("alpha"));  // the checkpoint cascades from its project
  Connection c(dir.file("q.db"), {});
  EXPECT_EQ(count_rows(c, "SELECT count(*) FROM model_checkpoints"), 1);
}

}  // namespace
}  // namespace qprio::store
