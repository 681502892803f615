// Multi-row statements of a SQLite commit: a cycle's per-test rows are written kRowsPerInsert to a
// statement (multi-row VALUES), the last few one by one, because SQLite's cost per statement run (start,
// halt, reset) was about as large as the cost of the row itself. Values the same for every row of a
// statement (the cycle's row id, its seq, the time) are parameters shared by all its rows, bound once per
// run: each bind was about 100 instructions.
// Not thread-safe: used on the writer connection by the thread that holds it.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "server/store/sqlite/statement.h"

namespace qprio::store {

inline constexpr int kRowsPerInsert = 128;

// `head` followed by `rows` copies of `row`, where ?k is shared parameter k and @c the row's column c,
// numbered after the `shared` ones: "(?1, @1, @2)" x 2 -> "(?1, ?2, ?3), (?1, ?4, ?5)".
std::string rows_sql(std::string_view head, std::string_view row, int shared, int columns, int rows);

// Runs `batch` (kRowsPerInsert rows) over rows 0..n-1 in order while a whole batch is left, then `single`
// for the rest; bind(statement, first parameter of the row, row k) binds row k's own parameters, and
// shared(statement) the `shared_count` shared ones before each run.
template <class Shared, class Bind>
void insert_rows(Statement& batch, Statement& single, std::size_t n, int shared_count, int columns, Shared&& shared,
                 Bind&& bind) {
  std::size_t k = 0;
  for (; k + kRowsPerInsert <= n; k += kRowsPerInsert) {
    shared(batch);
    for (int row = 0; row < kRowsPerInsert; ++row) {
      bind(batch, shared_count + row * columns + 1, k + static_cast<std::size_t>(row));
    }
    batch.run();
    batch.rewind();  // every parameter is bound again before the next run
  }
  batch.reset();
  for (; k < n; ++k) {
    shared(single);
    bind(single, shared_count + 1, k);
    single.run();
    single.reset();
  }
}

}  // namespace qprio::store
