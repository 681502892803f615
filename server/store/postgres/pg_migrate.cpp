#include "server/store/postgres/pg_migrate.h"

#include <string>

namespace qprio::store::pg {

namespace {

// Released when the scope ends, also on an exception (a lost connection releases it server-side).
class MigrationLock {
 public:
  explicit MigrationLock(PgConnection& connection) : connection_(connection) {
    connection_.exec("SELECT pg_advisory_lock($1)", PgParams().integer(kMigrationLockKey), "waiting for the migration lock");
  }
  ~MigrationLock() {
    try {
      if (connection_.healthy()) connection_.exec("SELECT pg_advisory_unlock($1)", PgParams().integer(kMigrationLockKey));
    } catch (...) {
      // The lock ends with the session anyway.
    }
  }
  MigrationLock(const MigrationLock&) = delete;
  MigrationLock& operator=(const MigrationLock&) = delete;

 private:
  PgConnection& connection_;
};

int stored_version(PgConnection& connection) {
  const PgResult exists = connection.exec("SELECT to_regclass('qprio_schema') IS NOT NULL", {}, "reading the schema version");
  if (exists.text(0, 0) != "t") {
    // A database with tables but no qprio_schema belongs to someone else: creating ours beside them
    // would mix two applications' data.
    const PgResult tables = connection.exec(
        "SELECT count(*) FROM pg_catalog.pg_tables WHERE schemaname = current_schema()", {}, "listing tables");
    if (tables.integer(0, 0) > 0) {
      throw StoreError(StoreErrorKind::not_a_database,
                       "the PostgreSQL database already holds tables of another application (no qprio_schema), "
                       "refusing to use it");
    }
    return 0;
  }
  const PgResult row = connection.exec("SELECT application, version FROM qprio_schema", {}, "reading the schema version");
  if (row.rows() != 1 || row.text(0, 0) != "qprio") {
    throw StoreError(StoreErrorKind::not_a_database, "the PostgreSQL database's qprio_schema table is not qprio's");
  }
  return static_cast<int>(row.integer(0, 1));
}

}  // namespace

int migrate_postgres(PgConnection& connection, std::span<const schema::Migration> migrations) {
  const int latest = migrations.empty() ? 0 : migrations.back().version;
  MigrationLock lock(connection);
  int version = stored_version(connection);
  if (version > latest) {
    throw StoreError(StoreErrorKind::schema_too_new,
                     "the PostgreSQL database has schema version " + std::to_string(version) +
                         ", newer than this binary's latest " + std::to_string(latest) +
                         "; it was written by a newer qpriod: upgrade qpriod or use another database");
  }
  for (const auto& migration : migrations) {
    if (migration.version <= version) continue;
    if (migration.version != version + 1) {
      throw StoreError(StoreErrorKind::other, "schema migrations are not contiguous: expected version " +
                                                  std::to_string(version + 1) + ", found " +
                                                  std::to_string(migration.version));
    }
    try {
      PgTransaction transaction(connection, PgTransactionMode::write);
      connection.exec(migration.sql, {}, "applying the migration");
      connection.run("DELETE FROM qprio_schema");
      connection.exec("INSERT INTO qprio_schema (application, version) VALUES ('qprio', $1)",
                      PgParams().integer(migration.version), "recording the schema version");
      transaction.commit();
    } catch (const StoreError& e) {
      throw StoreError(e.kind(), "migration " + std::string(migration.name) + " failed: " + e.what());
    }
    version = migration.version;
  }
  return version;
}

int migrate_postgres(PgConnection& connection) { return migrate_postgres(connection, schema::postgres_migrations()); }

int latest_postgres_schema_version() {
  const auto& all = schema::postgres_migrations();
  return all.empty() ? 0 : all.back().version;
}

}  // namespace qprio::store::pg
