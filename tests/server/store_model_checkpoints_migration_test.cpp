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
  auto state = store.load_project_state("alpha");
  ASSERT_TRUE(state && state->model);
  EXPECT_EQ(state->model->model_blob, (Blob{0xab, 0xcd, 0xef}));
  EXPECT_EQ(state->model->version, 3u);
  EXPECT_EQ(state->model->checkpoint_version, 3u);
  EXPECT_EQ(state->model->checkpoint_seq, 3u);
  EXPECT_EQ(state->model->hyperparameters, "{\"a\":1}");
  EXPECT_EQ(state->model->cycles_seen, 3u);
  EXPECT_TRUE(state->model_log.empty());
  const auto beta = store.load_project_state("beta");
  ASSERT_TRUE(beta && beta->model);
  EXPECT_EQ(beta->model->model_blob, (Blob{0x01, 0x02}));
  EXPECT_EQ(beta->model->checkpoint_seq, 0u);
  EXPECT_TRUE(beta->model_log.empty());

  // A delta cycle after the migration is read onto the migrated checkpoint; a checkpoint replaces it.
  NewCycle fourth = make_cycle("alpha", "c4", 2, 4);
  fourth.base_model_version = 3;
  fourth.model_delta = Blob{0x44};
  ASSERT_TRUE(store.commit_cycle(fourth).committed);
  state = store.load_project_state("alpha");
  ASSERT_TRUE(state && state->model);
  EXPECT_EQ(state->model->model_blob, (Blob{0xab, 0xcd, 0xef}));
  ASSERT_EQ(state->model_log.size(), 1u);
  EXPECT_EQ(state->model_log[0].seq, 4u);
  EXPECT_EQ(state->model_log[0].model_version, 4u);
  EXPECT_EQ(state->model_log[0].delta, (Blob{0x44}));
  ASSERT_TRUE(store.commit_cycle(make_cycle("alpha", "c5", 2, 5)).committed);
  state = store.load_project_state("alpha");
  ASSERT_TRUE(state && state->model);
  EXPECT_EQ(state->model->model_blob, make_cycle("alpha", "c5", 2, 5).model.model_blob);
  EXPECT_EQ(state->model->checkpoint_seq, 5u);
  EXPECT_TRUE(state->model_log.empty());
  EXPECT_TRUE(store.delete_project("alpha"));  // the checkpoint cascades from its project
  Connection c(dir.file("q.db"), {});
  EXPECT_EQ(count_rows(c, "SELECT count(*) FROM model_checkpoints"), 1);
}

}  // namespace
}  // namespace qprio::store
