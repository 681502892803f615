// Each backend's schema as ordered migrations, embedded from schema/<backend>/NNN_name.sql at build time.
// Immutable after static initialisation; safe to read from any thread.
#pragma once

#include <string_view>
#include <vector>

namespace qprio::schema {

struct Migration {
  int version;            // NNN of the file name; the schema version after applying it
  std::string_view name;  // file name without .sql
  std::string_view sql;
};

// Sorted by version, versions 1..N without gaps. SQLite (schema/sqlite/, PRAGMA user_version).
const std::vector<Migration>& migrations();
// PostgreSQL (schema/postgres/, the qprio_schema table), numbered on their own.
const std::vector<Migration>& postgres_migrations();

}  // namespace qprio::schema
