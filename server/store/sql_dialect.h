// SqlDialect: the two spellings of the SQL both backends share. A statement both run is written once, in
// SQLite's form (numbered parameters ?1, ?2, ...), and in_dialect gives PostgreSQL's ($1, $2, ...);
// by_name_order is how each sorts names in byte order (SQLite's BINARY, PostgreSQL's "C" collation).
// Pure functions; safe from any thread.
#pragma once

#include <string>
#include <string_view>

namespace qprio::store {

enum class SqlDialect { sqlite, postgres };

// `sql` with its parameters spelled for `dialect`: every '?' becomes '$' for PostgreSQL. The shared
// statements hold no '?' other than parameters (no string literal or operator contains one).
std::string in_dialect(std::string_view sql, SqlDialect dialect);

// What follows a name column in an ORDER BY for byte order: nothing on SQLite, COLLATE "C" on PostgreSQL.
std::string_view by_name_order(SqlDialect dialect) noexcept;

}  // namespace qprio::store
