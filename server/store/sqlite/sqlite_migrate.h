// Schema migration: brings a database to the newest embedded schema, tracked by PRAGMA user_version.
// Not thread-safe: runs on the writer connection before any other connection is opened.
#pragma once

#include <span>

#include "schema/migrations.h"
#include "server/store/sqlite/connection.h"

namespace qprio::store {

// Marks a qprio database (PRAGMA application_id, set by the first migration): 'qpri' in ASCII.
inline constexpr int kApplicationId = 0x71707269;

struct MigrationReport {
  int from_version = 0;
  int to_version = 0;
};

// Applies every migration newer than the database's user_version, in order, each in its own
// transaction together with its user_version bump (a crash leaves the database at a whole version).
// Throws StoreError: schema_too_new when the database is newer than `migrations` (nothing is
// touched), not_a_database when the file belongs to another application.
MigrationReport migrate(Connection& connection, std::span<const schema::Migration> migrations);

// The embedded migrations of this binary.
MigrationReport migrate(Connection& connection);
int latest_schema_version();

}  // namespace qprio::store
