// Statement: one prepared SQLite statement (RAII over sqlite3_stmt), with typed binds and columns.
// Not thread-safe: used by one thread at a time, like the Connection that prepared it.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

struct sqlite3;
struct sqlite3_stmt;

namespace qprio::store {

class Statement {
 public:
  // Prepares exactly one statement; trailing text other than whitespace is a misuse error.
  Statement(sqlite3* db, std::string_view sql, bool persistent = false);
  ~Statement();
  Statement(Statement&& other) noexcept;
  Statement& operator=(Statement&& other) noexcept;
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  // Parameters are 1-based, as in SQL. Text and blobs are bound without copying: the bytes must
  // stay alive until the statement is reset or stepped to completion.
  Statement& bind_int(int index, std::int64_t value);
  Statement& bind_double(int index, double value);
  Statement& bind_text(int index, std::string_view value);
  Statement& bind_blob(int index, std::span<const std::uint8_t> value);
  Statement& bind_null(int index);
  // The value, or NULL for an empty optional.
  Statement& bind_optional_int(int index, const std::optional<std::int64_t>& value);
  Statement& bind_optional_double(int index, const std::optional<double>& value);
  Statement& bind_optional_text(int index, const std::optional<std::string_view>& value);

  // True when a row is available, false when the statement has finished. Throws StoreError.
  bool step();
  // Steps a statement that returns no rows (or whose rows are not wanted) to completion. On a
  // statement that already finished, SQLite starts it again: call it on a fresh or reset one.
  void run();
  // Ready to run again with fresh bindings; never throws (an earlier step already reported errors).
  void reset() noexcept;
  // Ready to run again keeping the bindings, for a loop that binds every parameter again before each
  // run (clearing hundreds of parameters per run was 2% of a 100,000-test commit). Never throws.
  void rewind() noexcept;

  // Columns are 0-based. Views stay valid until the next step or reset.
  bool is_null(int column) const;
  std::int64_t column_int(int column) const;
  double column_double(int column) const;
  std::optional<double> column_optional_double(int column) const;  // empty for NULL
  std::string_view column_text(int column) const;
  std::span<const std::uint8_t> column_blob(int column) const;

  std::string_view sql() const;

 private:
  sqlite3* db_ = nullptr;
  sqlite3_stmt* stmt_ = nullptr;
};

// Resets a statement borrowed from a connection's cache when the borrowing scope ends, so a
// half-read SELECT never pins a snapshot (which would hold back WAL checkpoints).
class StatementUse {
 public:
  explicit StatementUse(Statement& statement) noexcept : statement_(&statement) {}
  ~StatementUse() { statement_->reset(); }
  StatementUse(const StatementUse&) = delete;
  StatementUse& operator=(const StatementUse&) = delete;

  Statement* operator->() const noexcept { return statement_; }
  Statement& operator*() const noexcept { return *statement_; }

 private:
  Statement* statement_;
};

}  // namespace qprio::store
