// StoreError: the one exception type the storage layer throws, classified by what the caller can do about it.
// Immutable value; safe to copy and read from any thread.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace qprio::store {

enum class StoreErrorKind {
  busy,              // another connection held a lock beyond the busy timeout; retrying may succeed
  constraint,        // a row broke a UNIQUE/CHECK/FOREIGN KEY rule; the whole transaction was undone
  stale_version,     // the write was based on a model version that is no longer the committed one; nothing
                     // was written, and a retry against the committed version may succeed
  corrupt,           // the database file is damaged
  not_a_database,    // the file is not a SQLite database, or the database belongs to another application
  schema_too_new,    // the database was written by a newer qpriod (its schema version is too high)
  cannot_open,       // the file could not be opened (missing directory, permissions)
  io,                // a read, write or sync failed, or the disk is full
  read_only,         // a write was attempted on a read-only database or file system
  invalid_argument,  // the caller passed a value the schema cannot represent; nothing was written
  unavailable,       // the database server cannot be reached (down, restarting, network); retrying later may succeed
  other,
};

std::string_view to_string(StoreErrorKind kind) noexcept;

class StoreError : public std::runtime_error {
 public:
  // `message` is complete: it names the operation and, for database failures, the database's own text.
  StoreError(StoreErrorKind kind, std::string message, int sqlite_code = 0);

  StoreErrorKind kind() const noexcept { return kind_; }
  // SQLite's extended result code, 0 when the error did not come from SQLite.
  int sqlite_code() const noexcept { return sqlite_code_; }

 private:
  StoreErrorKind kind_;
  int sqlite_code_;
};

}  // namespace qprio::store
