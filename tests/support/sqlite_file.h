// Direct access to a test's SQLite file beside the store that owns it: the answer of a count query, and
// statements run on the file (the damage a bad disk or a bad restore leaves, which no Store call can make).
// Each call opens its own connection; not for a file another thread writes through the same call.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "server/store/sqlite/connection.h"

namespace qprio::testing {

// The integer the first row of `sql` (a SELECT count(*) ...) answers; a test failure, and 0, when it
// answers no row.
inline std::int64_t count_rows(store::Connection& c, const std::string& sql) {
  auto s = c.prepare(sql);
  const bool has_row = s.step();
  EXPECT_TRUE(has_row) << sql;
  return has_row ? s.column_int(0) : 0;
}

// Runs `sql` (statements without rows) on the SQLite file at `db` through a connection of its own.
inline void run_sql(const std::filesystem::path& db, std::string_view sql) {
  store::Connection c(db, store::ConnectionOptions{});
  c.exec(sql);
}

}  // namespace qprio::testing
