#include "server/store/sqlite/sqlite_migrate.h"

#include <string>

#include "server/store/store_error.h"
#include "server/store/sqlite/transaction.h"

namespace qprio::store {

namespace {

// Built by appending: GCC 12 reports a false -Wrestrict for "'" + std::string + "'".
std::string quoted(const Connection& c) {
  std::string text;
  text.push_back('\'');
  text.append(c.path().native());
  text.push_back('\'');
  return text;
}

}  // namespace

MigrationReport migrate(Connection& connection, std::span<const schema::Migration> migrations) {
  const int latest = migrations.empty() ? 0 : migrations.back().version;
  MigrationReport report;
  report.from_version = static_cast<int>(connection.pragma_int("user_version"));
  report.to_version = report.from_version;

  const auto application_id = connection.pragma_int("application_id");
  if (application_id != 0 && application_id != kApplicationId) {
    throw StoreError(StoreErrorKind::not_a_database,
                     "database " + quoted(connection) + " belongs to another application (application_id " +
                         std::to_string(application_id) + "), refusing to use it");
  }
  if (report.from_version > latest) {
    throw StoreError(StoreErrorKind::schema_too_new,
                     "database " + quoted(connection) + " has schema version " + std::to_string(report.from_version) +
                         ", newer than this binary's latest " + std::to_string(latest) +
                         "; it was written by a newer qpriod: upgrade qpriod or use another database file");
  }
  if (report.from_version == 0 && application_id == 0 &&
      connection.pragma_int("page_count") > 0) {
    // An existing SQLite file never touched by qprio: creating our tables inside it would mix two
    // applications' data.
    Statement tables = connection.prepare("SELECT count(*) FROM sqlite_schema");
    tables.step();
    if (tables.column_int(0) > 0) {
      throw StoreError(StoreErrorKind::not_a_database,
                       "database " + quoted(connection) +
                           " already holds tables of another application (no qprio schema version), refusing to use it");
    }
  }

  for (const auto& migration : migrations) {
    if (migration.version <= report.to_version) continue;
    if (migration.version != report.to_version + 1) {
      throw StoreError(StoreErrorKind::other, "schema migrations are not contiguous: expected version " +
                                                  std::to_string(report.to_version + 1) + ", found " +
                                                  std::to_string(migration.version));
    }
    Transaction transaction(connection, TransactionMode::immediate);
    try {
      connection.exec(migration.sql);
      connection.exec("PRAGMA user_version=" + std::to_string(migration.version));
      transaction.commit();
    } catch (const StoreError& e) {
      throw StoreError(e.kind(), "migration " + std::string(migration.name) + " failed: " + e.what(), e.sqlite_code());
    }
    report.to_version = migration.version;
  }
  return report;
}

MigrationReport migrate(Connection& connection) { return migrate(connection, schema::migrations()); }

int latest_schema_version() {
  const auto& all = schema::migrations();
  return all.empty() ? 0 : all.back().version;
}

}  // namespace qprio::store
