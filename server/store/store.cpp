#include "server/store/store.h"

#include <system_error>

#include "server/store/migrate.h"

namespace qprio::store {

namespace {

Connection open_writer(const std::filesystem::path& path, const StoreOptions& options, int& schema_version) {
  ConnectionOptions connection_options;
  connection_options.busy_timeout = options.busy_timeout;
  connection_options.synchronous = options.synchronous;
  Connection writer(path, connection_options);
  // A 16 MiB page cache keeps the b-tree interior pages of many projects resident for commits; the
  // journal size limit truncates a WAL that grew under a long reader back to 64 MiB after checkpoints.
  writer.exec("PRAGMA cache_size=-16384");
  writer.exec("PRAGMA journal_size_limit=67108864");
  schema_version = migrate(writer).to_version;
  return writer;
}

ConnectionOptions reader_options(const StoreOptions& options) {
  ConnectionOptions connection_options;
  connection_options.read_only = true;
  connection_options.busy_timeout = options.busy_timeout;
  connection_options.synchronous = options.synchronous;
  return connection_options;
}

std::uint64_t size_or_zero(const std::filesystem::path& path) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  return ec ? 0 : static_cast<std::uint64_t>(size);
}

}  // namespace

// Readers open after the writer has migrated: they then see WAL mode and the finished schema.
Store::Store(const std::filesystem::path& path, StoreOptions options)
    : path_(path),
      options_(options),
      writer_(open_writer(path, options, schema_version_)),
      readers_(path, options.readers, reader_options(options)) {}

void Store::ping() const {
  auto reader = readers_.acquire();
  auto s = reader->cached("SELECT count(*) FROM sqlite_schema");
  s->step();
}

DatabaseSize Store::database_size() const {
  DatabaseSize size;
  size.main_bytes = size_or_zero(path_);
  size.wal_bytes = size_or_zero(std::filesystem::path(path_.string() + "-wal"));
  return size;
}

}  // namespace qprio::store
