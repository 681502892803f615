#include "server/store/store_error.h"

#include <sqlite3.h>

#include <string>

#include "server/store/sqlite/sqlite_error.h"

#include "core/util/enum_names.h"

namespace qprio::store {

std::string_view to_string(StoreErrorKind kind) noexcept {
  static constexpr auto kNames = util::make_enum_names<StoreErrorKind>({{StoreErrorKind::busy, "busy"},
                                                                        {StoreErrorKind::constraint, "constraint"},
                                                                        {StoreErrorKind::stale_version, "stale_version"},
                                                                        {StoreErrorKind::corrupt, "corrupt"},
                                                                        {StoreErrorKind::not_a_database, "not_a_database"},
                                                                        {StoreErrorKind::schema_too_new, "schema_too_new"},
                                                                        {StoreErrorKind::cannot_open, "cannot_open"},
                                                                        {StoreErrorKind::io, "io"},
                                                                        {StoreErrorKind::read_only, "read_only"},
                                                                        {StoreErrorKind::invalid_argument, "invalid_argument"},
                                                                        {StoreErrorKind::unavailable, "unavailable"},
                                                                        {StoreErrorKind::other, "other"}});
  const std::string_view name = kNames.name(kind);
  return name.empty() ? "other" : name;
}

StoreError::StoreError(StoreErrorKind kind, std::string message, int sqlite_code)
    : std::runtime_error(std::move(message)), kind_(kind), sqlite_code_(sqlite_code) {}

StoreErrorKind kind_of_sqlite_code(int code) noexcept {
  switch (code & 0xff) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED: return StoreErrorKind::busy;
    case SQLITE_CONSTRAINT: return StoreErrorKind::constraint;
    case SQLITE_CORRUPT: return StoreErrorKind::corrupt;
    case SQLITE_NOTADB: return StoreErrorKind::not_a_database;
    case SQLITE_CANTOPEN: return StoreErrorKind::cannot_open;
    case SQLITE_IOERR:
    case SQLITE_FULL:
    case SQLITE_PROTOCOL: return StoreErrorKind::io;
    case SQLITE_READONLY:
    case SQLITE_PERM: return StoreErrorKind::read_only;
    case SQLITE_TOOBIG:
    case SQLITE_RANGE:
    case SQLITE_MISMATCH: return StoreErrorKind::invalid_argument;
    default: return StoreErrorKind::other;
  }
}

void throw_sqlite_error(sqlite3* db, int code, std::string_view context) {
  // The connection's message is more specific than the generic text of the code (it names the
  // constraint or the column), but only when it belongs to this failure.
  const char* detail = (db != nullptr && sqlite3_errcode(db) != SQLITE_OK) ? sqlite3_errmsg(db)
                                                                          : sqlite3_errstr(code);
  std::string message(context);
  message += ": ";
  message += detail;
  message += " (SQLite code ";
  message += std::to_string(code);
  message += ")";
  throw StoreError(kind_of_sqlite_code(code), std::move(message), code);
}

}  // namespace qprio::store
