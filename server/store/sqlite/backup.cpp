#include "server/store/sqlite/backup.h"

#include <fcntl.h>
#include <sqlite3.h>
#include <unistd.h>

#include <chrono>
#include <memory>
#include <string>
#include <system_error>
#include <thread>

#include "server/store/sqlite/connection.h"
#include "server/store/sqlite/sqlite_migrate.h"
#include "server/store/sqlite/sqlite_error.h"

namespace qprio::store {

namespace fs = std::filesystem;

namespace {

struct CloseDb {
  void operator()(sqlite3* db) const noexcept { sqlite3_close(db); }
};
using DbHandle = std::unique_ptr<sqlite3, CloseDb>;

std::string quoted(const fs::path& path) {
  std::string text;
  text.push_back('\'');
  text.append(path.native());
  text.push_back('\'');
  return text;
}

DbHandle open_raw(const fs::path& path, int flags, const std::string& what) {
  sqlite3* db = nullptr;
  const int rc = sqlite3_open_v2(path.c_str(), &db, flags | SQLITE_OPEN_EXRESCODE, nullptr);
  DbHandle handle(db);
  if (rc != SQLITE_OK) throw_sqlite_error(handle.get(), rc, "cannot open " + what + " " + quoted(path));
  sqlite3_extended_result_codes(handle.get(), 1);
  sqlite3_busy_timeout(handle.get(), 5000);
  return handle;
}

// fsync of a file or directory; the backup is only a backup once it is on disk.
void sync_path(const fs::path& path, bool directory) {
  const int fd = ::open(path.c_str(), (directory ? O_DIRECTORY : 0) | O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    throw StoreError(StoreErrorKind::io, "cannot open " + quoted(path) + " to sync it: " +
                                             std::error_code(errno, std::generic_category()).message());
  }
  const int rc = ::fsync(fd);
  const int error = errno;
  ::close(fd);
  if (rc != 0) {
    throw StoreError(StoreErrorKind::io,
                     "cannot sync " + quoted(path) + ": " + std::error_code(error, std::generic_category()).message());
  }
}

void check_identity(Connection& c, const fs::path& file) {
  const auto application_id = c.pragma_int("application_id");
  if (application_id != kApplicationId) {
    throw StoreError(StoreErrorKind::not_a_database,
                     quoted(file) + " is not a qprio database (application_id " + std::to_string(application_id) + ")");
  }
  const auto version = c.pragma_int("user_version");
  if (version < 1) {
    throw StoreError(StoreErrorKind::not_a_database, quoted(file) + " has no qprio schema (user_version 0)");
  }
  if (version > latest_schema_version()) {
    throw StoreError(StoreErrorKind::schema_too_new,
                     quoted(file) + " has schema version " + std::to_string(version) + ", newer than this binary's " +
                         std::to_string(latest_schema_version()) + ": use a newer qpriod");
  }
}

}  // namespace

DatabaseCheck check_database(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) {
    throw StoreError(StoreErrorKind::cannot_open, quoted(file) + " is not a file");
  }
  ConnectionOptions options;
  options.read_only = true;
  Connection c(file, options);
  check_identity(c, file);
  {
    Statement s = c.prepare("PRAGMA integrity_check");
    std::string problems;
    int rows = 0;
    while (s.step()) {
      const std::string line(s.column_text(0));
      if (line == "ok" && rows == 0) continue;
      if (rows++ < 5) problems.append(problems.empty() ? "" : "; ").append(line);
    }
    if (rows > 0) {
      throw StoreError(StoreErrorKind::corrupt, quoted(file) + " fails PRAGMA integrity_check: " + problems);
    }
  }
  {
    Statement s = c.prepare("PRAGMA foreign_key_check");
    if (s.step()) {
      throw StoreError(StoreErrorKind::corrupt, quoted(file) + " fails PRAGMA foreign_key_check (table " +
                                                    std::string(s.column_text(0)) + ")");
    }
  }
  DatabaseCheck check;
  check.schema_version = static_cast<int>(c.pragma_int("user_version"));
  check.latest_schema_version = latest_schema_version();
  {
    Statement s = c.prepare("SELECT (SELECT count(*) FROM projects), (SELECT count(*) FROM cycles)");
    s.step();
    check.projects = static_cast<std::uint64_t>(s.column_int(0));
    check.cycles = static_cast<std::uint64_t>(s.column_int(1));
  }
  check.bytes = static_cast<std::uint64_t>(fs::file_size(file, ec));
  return check;
}

DatabaseCheck backup_database(const fs::path& db, const fs::path& to) {
  std::error_code ec;
  if (!fs::is_regular_file(db, ec)) throw StoreError(StoreErrorKind::cannot_open, "no database file " + quoted(db));
  if (fs::exists(to, ec) && fs::equivalent(db, to, ec)) {
    throw StoreError(StoreErrorKind::invalid_argument, "the backup " + quoted(to) + " would overwrite the database");
  }
  const fs::path directory = to.has_parent_path() ? to.parent_path() : fs::path(".");
  if (!fs::is_directory(directory, ec)) {
    throw StoreError(StoreErrorKind::cannot_open, "the backup's directory " + quoted(directory) + " does not exist");
  }

  // The source through the store's own connection type (read-only): a live daemon's WAL and its
  // readers are shared, never disturbed.
  ConnectionOptions source_options;
  source_options.read_only = true;
  Connection source(db, source_options);
  check_identity(source, db);

  const fs::path temporary =
      directory / std::string(".").append(to.filename().string()).append(".tmp-").append(std::to_string(::getpid()));
  fs::remove(temporary, ec);
  struct RemoveOnFailure {
    const fs::path& path;
    bool keep = false;
    ~RemoveOnFailure() {
      if (!keep) {
        std::error_code ignored;  // cleanup of a failed attempt; the original error is what is reported
        fs::remove(path, ignored);
        fs::remove(fs::path(path.string() + "-journal"), ignored);
      }
    }
  } cleanup{temporary};
  {
    DbHandle destination = open_raw(temporary, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, "backup file");
    sqlite3_backup* backup = sqlite3_backup_init(destination.get(), "main", source.handle(), "main");
    if (backup == nullptr) {
      throw_sqlite_error(destination.get(), sqlite3_errcode(destination.get()), "cannot start the backup");
    }
    // Everything in one step: one read transaction on the source, so the copy is one consistent
    // snapshot however much the daemon writes meanwhile (in WAL mode it is never blocked by it).
    int rc = SQLITE_OK;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    do {
      rc = sqlite3_backup_step(backup, -1);
      if ((rc == SQLITE_BUSY || rc == SQLITE_LOCKED) && std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        continue;
      }
      break;
    } while (true);
    const int finish = sqlite3_backup_finish(backup);
    if (rc != SQLITE_DONE) throw_sqlite_error(destination.get(), rc, "backup of " + quoted(db) + " failed");
    if (finish != SQLITE_OK) throw_sqlite_error(destination.get(), finish, "backup of " + quoted(db) + " failed");
    // A self-contained file: no -wal beside it is needed to read it.
    char* error = nullptr;
    const int mode = sqlite3_exec(destination.get(), "PRAGMA journal_mode=DELETE", nullptr, nullptr, &error);
    sqlite3_free(error);
    if (mode != SQLITE_OK) throw_sqlite_error(destination.get(), mode, "cannot finish the backup file");
  }
  sync_path(temporary, false);
  DatabaseCheck check = check_database(temporary);
  fs::rename(temporary, to, ec);
  if (ec) throw StoreError(StoreErrorKind::io, "cannot rename the backup to " + quoted(to) + ": " + ec.message());
  cleanup.keep = true;
  sync_path(directory, true);
  return check;
}

}  // namespace qprio::store
