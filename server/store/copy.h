// Copying a whole qpriod database into an empty one, across backends (SQLite file <-> PostgreSQL):
// every row of every table with its ids, read from one snapshot of the source and written in one
// transaction of the destination, so the copy answers every Store call as the source did.
// Stateless function; opens its own stores, so safe from any thread.
#pragma once

#include <cstdint>
#include <map>
#include <string>

namespace qprio::store {

struct CopyReport {
  std::map<std::string, std::uint64_t> rows;  // per table
  std::uint64_t projects() const { return rows.count("projects") ? rows.at("projects") : 0; }
  std::uint64_t cycles() const { return rows.count("cycles") ? rows.at("cycles") : 0; }
};

// `from` and `to` are --db strings (a SQLite path or a PostgreSQL URI); both are migrated to the
// newest schema first. Throws StoreError: invalid_argument when they are the same database or `to`
// already holds a project, and whatever opening or writing them throws; the destination is unchanged then.
CopyReport copy_database(const std::string& from, const std::string& to);

}  // namespace qprio::store
