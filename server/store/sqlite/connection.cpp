// Connection (connection.h): one SQLite handle, opened and configured for qprio, with its statement cache.
// Not thread-safe: one thread at a time.
#include "server/store/sqlite/connection.h"

#include <sqlite3.h>

#include <string>
#include <utility>

#include "server/store/sqlite/sqlite_error.h"

namespace qprio::store {

namespace {

std::string_view synchronous_name(Synchronous s) {
  switch (s) {
    case Synchronous::off: return "OFF";
    case Synchronous::normal: return "NORMAL";
    case Synchronous::full: return "FULL";
    case Synchronous::extra: return "EXTRA";
  }
  return "FULL";
}

// Built by appending: GCC 12 reports a false -Wrestrict for "'" + std::string + "'".
std::string quoted(const std::filesystem::path& path) {
  std::string text;
  text.reserve(path.native().size() + 2);
  text.push_back('\'');
  text.append(path.native());
  text.push_back('\'');
  return text;
}

}  // namespace

Connection::Connection(const std::filesystem::path& path, const ConnectionOptions& options) : path_(path) {
  const int flags = (options.read_only ? SQLITE_OPEN_READONLY : (SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE)) |
                    SQLITE_OPEN_NOMUTEX | SQLITE_OPEN_EXRESCODE;
  const int rc = sqlite3_open_v2(path.c_str(), &db_, flags, nullptr);
  if (rc != SQLITE_OK) {
    sqlite3* failed = std::exchange(db_, nullptr);
    try {
      throw_sqlite_error(failed, rc, "cannot open database " + quoted(path));
    } catch (...) {
      sqlite3_close(failed);
      throw;
    }
  }
  try {
    configure(options);
  } catch (const StoreError& e) {
    close();
    if (e.kind() == StoreErrorKind::not_a_database) {
      throw StoreError(StoreErrorKind::not_a_database,
                       quoted(path) + " is not a SQLite database (SQLite: " + sqlite3_errstr(e.sqlite_code()) + ")",
                       e.sqlite_code());
    }
    throw;
  }
}

void Connection::configure(const ConnectionOptions& options) {
  sqlite3_extended_result_codes(db_, 1);
  sqlite3_busy_timeout(db_, static_cast<int>(options.busy_timeout.count()));
  // The first statement that reads the file header: a file that is not a database fails here.
  // Only the writer switches the journal mode; the mode is stored in the file, readers inherit it.
  if (!options.read_only) {
    Statement wal(db_, "PRAGMA journal_mode=WAL");
    const bool have_row = wal.step();
    const std::string mode = have_row ? std::string(wal.column_text(0)) : std::string();
    if (mode != "wal") {
      throw StoreError(StoreErrorKind::io,
                       "database " + quoted(path_) + ": cannot switch to WAL journal mode (got '" + mode + "')");
    }
    // Each multi-row INSERT of a commit may abort on a CHECK, so SQLite keeps a statement journal of
    // the pages it changes; in a temporary file that was a third of a 100,000-test commit's wall time
    // (330-350 -> 226-253 ms). In memory it lives only as long as one statement.
    exec("PRAGMA temp_store=MEMORY");
  } else {
    pragma_int("schema_version");
  }
  exec("PRAGMA foreign_keys=ON");
  exec(std::string("PRAGMA synchronous=") + std::string(synchronous_name(options.synchronous)));
}

Connection::~Connection() { close(); }

Connection::Connection(Connection&& other) noexcept
    : db_(std::exchange(other.db_, nullptr)), path_(std::move(other.path_)), cache_(std::move(other.cache_)) {}

Connection& Connection::operator=(Connection&& other) noexcept {
  if (this != &other) {
    close();
    db_ = std::exchange(other.db_, nullptr);
    path_ = std::move(other.path_);
    cache_ = std::move(other.cache_);
  }
  return *this;
}

void Connection::close() noexcept {
  // Statements must be finalized before the handle can close.
  cache_.clear();
  if (db_ != nullptr) {
    sqlite3_close(db_);
    db_ = nullptr;
  }
}

void Connection::exec(std::string_view sql) {
  const std::string text(sql);
  char* error = nullptr;
  const int rc = sqlite3_exec(db_, text.c_str(), nullptr, nullptr, &error);
  if (error != nullptr) sqlite3_free(error);
  if (rc != SQLITE_OK) {
    constexpr std::size_t kMaxSql = 120;
    std::string context = "exec [" + text.substr(0, kMaxSql) + (text.size() > kMaxSql ? "...]" : "]");
    throw_sqlite_error(db_, rc, context);
  }
}

Statement Connection::prepare(std::string_view sql) { return Statement(db_, sql); }

StatementUse Connection::cached(std::string_view sql) {
  auto it = cache_.find(sql);
  if (it == cache_.end()) {
    it = cache_.emplace(std::string(sql), std::make_unique<Statement>(db_, sql, true)).first;
  }
  return StatementUse(*it->second);
}

std::int64_t Connection::pragma_int(std::string_view name) {
  Statement statement(db_, "PRAGMA " + std::string(name));
  if (!statement.step()) {
    throw StoreError(StoreErrorKind::other, "PRAGMA " + std::string(name) + " returned no value");
  }
  return statement.column_int(0);
}

std::int64_t Connection::changes() const noexcept { return sqlite3_changes64(db_); }

std::int64_t Connection::last_insert_rowid() const noexcept { return sqlite3_last_insert_rowid(db_); }

}  // namespace qprio::store
