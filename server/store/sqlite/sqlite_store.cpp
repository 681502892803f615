// SqliteStore's construction (the writer migrates, then the readers and the checkpointer open), the
// test-id cache's check against other writers, and the health reads (ping, database_size). Thread-safe
// as SqliteStore.
#include "server/store/sqlite/sqlite_store.h"

#include <sys/stat.h>
#include <sys/statvfs.h>

#include <cerrno>
#include <cstring>
#include <system_error>

#include "server/store/sqlite/sqlite_migrate.h"

namespace qprio::store {

namespace {

// Every connection of the store: the writer and the checkpoint connection as they are, the readers
// read-only. synchronous=FULL also syncs the database file a checkpoint has written to.
ConnectionOptions connection_options(const StoreOptions& options) {
  ConnectionOptions result;
  result.busy_timeout = options.busy_timeout;
  result.synchronous = options.synchronous;
  return result;
}

Connection open_writer(const std::filesystem::path& path, const StoreOptions& options) {
  Connection writer(path, connection_options(options));
  // A 16 MiB page cache keeps the b-tree interior pages of many projects resident for commits; the
  // journal size limit truncates a WAL that grew under a long reader back to 64 MiB after checkpoints.
  writer.exec("PRAGMA cache_size=-16384");
  writer.exec("PRAGMA journal_size_limit=67108864");
  migrate(writer);
  return writer;
}

ConnectionOptions reader_options(const StoreOptions& options) {
  ConnectionOptions read_only = connection_options(options);
  read_only.read_only = true;
  return read_only;
}

// The WAL may legitimately not exist (before the first write, after a clean close): 0 then. Any other
// failure, and any failure for the database file itself, is an error, not a size of 0.
std::uint64_t file_bytes(const std::filesystem::path& path, bool may_be_absent) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (!ec) return static_cast<std::uint64_t>(size);
  if (may_be_absent && ec == std::errc::no_such_file_or_directory) return 0;
  throw StoreError(StoreErrorKind::io, "cannot read the size of " + path.string() + ": " + ec.message());
}

std::optional<FileIdentity> identity_of(const std::filesystem::path& path, int& error) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    error = errno;
    return std::nullopt;
  }
  return FileIdentity{static_cast<std::uint64_t>(st.st_dev), static_cast<std::uint64_t>(st.st_ino)};
}

FileIdentity identity_at_open(const std::filesystem::path& path) {
  int error = 0;
  if (auto identity = identity_of(path, error)) return *identity;
  throw StoreError(StoreErrorKind::cannot_open,
                   "database " + path.string() + " vanished right after opening: " + std::strerror(error));
}

}  // namespace

// Readers open after the writer has migrated: they then see WAL mode and the finished schema.
SqliteStore::SqliteStore(const std::filesystem::path& path, StoreOptions options)
    : path_(path),
      writer_(open_writer(path, options)),
      opened_file_(identity_at_open(path)),
      readers_(path, options.readers, reader_options(options)),
      checkpointer_(path, connection_options(options)),
      test_ids_(options.test_id_cache_bytes) {
  checkpointer_.install(writer_);
}

void SqliteStore::check_test_id_cache() {
  const std::int64_t now = writer_.pragma_int("data_version");
  if (now != data_version_) test_ids_.clear();
  data_version_ = now;
}

void SqliteStore::ping() const {
  int error = 0;
  const auto current = identity_of(path_, error);
  if (!current) {
    throw StoreError(StoreErrorKind::io, "database " + path_.string() + " is gone: " + std::strerror(error));
  }
  if (*current != opened_file_) {
    throw StoreError(StoreErrorKind::io,
                     "database " + path_.string() + " was replaced by another file since it was opened");
  }
  struct statvfs fs {};
  if (::statvfs(path_.c_str(), &fs) == 0 && (fs.f_flag & ST_RDONLY) != 0) {
    throw StoreError(StoreErrorKind::read_only, "the file system of database " + path_.string() + " is read-only");
  }
  auto reader = readers_.acquire();
  auto s = reader->cached("SELECT count(*) FROM sqlite_schema");
  s->step();
  checkpointer_.check();
}

DatabaseSize SqliteStore::database_size() const {
  DatabaseSize size;
  size.main_bytes = file_bytes(path_, false);
  size.wal_bytes = file_bytes(std::filesystem::path(path_.string() + "-wal"), true);
  return size;
}

}  // namespace qprio::store
