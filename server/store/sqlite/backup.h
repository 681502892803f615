// Backups of a qpriod database: a consistent copy taken with SQLite's online backup API while the
// daemon keeps writing (one read snapshot of the source; writers are not blocked in WAL mode), and
// the check that a file is fit to restore (PRAGMA integrity_check, qprio's application id, a schema
// version this binary can migrate).
// Stateless functions; each opens its own connections, so they are safe from any thread or process.
#pragma once

#include <filesystem>

#include "server/store/maintenance.h"

namespace qprio::store {

// Copies the database at `db` to `to`: written to a temporary file beside `to`, checked with
// check_database, then renamed over `to` (an existing backup is replaced only by a verified one).
// The copy is a single self-contained file (rollback journal mode; qpriod switches it to WAL when
// it opens it). Throws StoreError: cannot_open (no such database), not_a_database, schema_too_new,
// invalid_argument (`to` is the database itself), corrupt (the copy fails the check), io, busy.
DatabaseCheck backup_database(const std::filesystem::path& db, const std::filesystem::path& to);

// Opens `file` read-only and checks it: PRAGMA integrity_check is "ok", foreign keys hold, the
// application id is qprio's and the schema version is between 1 and this binary's newest.
// Throws StoreError naming what failed (corrupt, not_a_database, schema_too_new, cannot_open).
DatabaseCheck check_database(const std::filesystem::path& file);

}  // namespace qprio::store
