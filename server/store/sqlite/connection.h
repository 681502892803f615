// Connection: one open SQLite database handle (RAII over sqlite3*), configured for qprio, with a
// per-connection cache of prepared statements.
// Not thread-safe: one thread at a time (opened in SQLite's multi-thread mode, no internal mutex).
#pragma once

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <unordered_map>

#include "server/store/sqlite/statement.h"

struct sqlite3;

namespace qprio::store {

// PRAGMA synchronous. In WAL mode NORMAL survives a process crash but may lose the last commits on
// power loss or an OS crash; FULL fsyncs the WAL on every commit, so a commit that returned is on
// disk. qprio answers 2xx only after a commit, and promises that 2xx means durable: FULL.
enum class Synchronous { off, normal, full, extra };

struct ConnectionOptions {
  bool read_only = false;
  // SQLite retries a locked database for this long before failing with StoreErrorKind::busy.
  std::chrono::milliseconds busy_timeout{5000};
  Synchronous synchronous = Synchronous::full;
};

class Connection {
 public:
  // Opens (creating unless read_only) and configures: WAL journal (writer only: it is persistent in
  // the file), foreign_keys=ON, busy_timeout, synchronous. Throws StoreError; a file that is not a
  // SQLite database gives StoreErrorKind::not_a_database.
  Connection(const std::filesystem::path& path, const ConnectionOptions& options);
  ~Connection();
  Connection(Connection&&) noexcept;
  Connection& operator=(Connection&&) noexcept;
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  // Runs one or more statements that return no rows. Throws StoreError with `sql` in the message.
  void exec(std::string_view sql);
  // A one-off prepared statement.
  Statement prepare(std::string_view sql);
  // The statement for `sql`, prepared on first use and reused afterwards; reset when the use ends.
  StatementUse cached(std::string_view sql);

  // Integer result of a PRAGMA such as "user_version".
  std::int64_t pragma_int(std::string_view name);
  std::int64_t changes() const noexcept;
  std::int64_t last_insert_rowid() const noexcept;

  sqlite3* handle() const noexcept { return db_; }
  const std::filesystem::path& path() const noexcept { return path_; }

 private:
  // Extended result codes, busy timeout, WAL (writer) or a first read of the header (reader),
  // statement journals in memory (writer), foreign keys, synchronous. Throws StoreError.
  void configure(const ConnectionOptions& options);
  void close() noexcept;

  // Transparent, so a lookup by string_view does not allocate.
  struct SqlHash {
    using is_transparent = void;
    std::size_t operator()(std::string_view sql) const noexcept { return std::hash<std::string_view>{}(sql); }
  };

  sqlite3* db_ = nullptr;
  std::filesystem::path path_;
  std::unordered_map<std::string, std::unique_ptr<Statement>, SqlHash, std::equal_to<>> cache_;
};

}  // namespace qprio::store
