// open_store: the one place that decides which backend a --db string names.
#include <memory>
#include <string>

#include "server/store/postgres/postgres_store.h"
#include "server/store/sqlite/sqlite_store.h"
#include "server/store/store.h"

namespace qprio::store {

bool is_postgres_uri(std::string_view db) noexcept {
  return db.starts_with("postgresql://") || db.starts_with("postgres://");
}

std::unique_ptr<Store> open_store(const std::string& db, StoreOptions options) {
  if (is_postgres_uri(db)) return std::make_unique<PostgresStore>(db, options);
  return std::make_unique<SqliteStore>(db, options);
}

std::string redacted_db(std::string_view db) {
  if (!is_postgres_uri(db)) return std::string(db);
  // scheme://user:password@host... -> scheme://user:***@host...; the password sits between the first
  // ':' after the scheme and the last '@' of the authority (before any '/', '?').
  const std::size_t authority = db.find("://") + 3;
  std::size_t end = db.find_first_of("/?", authority);
  if (end == std::string_view::npos) end = db.size();
  const std::size_t at = db.rfind('@', end);
  if (at == std::string_view::npos || at < authority) return std::string(db);
  const std::size_t colon = db.find(':', authority);
  if (colon == std::string_view::npos || colon > at) return std::string(db);
  std::string out(db.substr(0, colon + 1));
  out += "***";
  out += db.substr(at);
  return out;
}

}  // namespace qprio::store
