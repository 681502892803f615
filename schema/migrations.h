// The SQLite schema as ordered migrations, embedded from schema/NNN_name.sql at build time.
// Immutable after static initialisation; safe to read from any thread.
#pragma once

#include <string_view>
#include <vector>

namespace qprio::schema {

struct Migration {
  int version;            // NNN of the file name; PRAGMA user_version after applying it
  std::string_view name;  // file name without .sql
  std::string_view sql;
};

// Sorted by version, versions 1..N without gaps.
const std::vector<Migration>& migrations();

}  // namespace qprio::schema
