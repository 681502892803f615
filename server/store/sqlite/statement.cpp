#include "server/store/sqlite/statement.h"

#include <sqlite3.h>

#include <cctype>
#include <string>
#include <utility>

#include "server/store/sqlite/sqlite_error.h"

namespace qprio::store {

namespace {

std::string context_for(std::string_view what, std::string_view sql) {
  std::string text(what);
  text += " [";
  // Long statements are cut: the message must stay readable in a log line.
  constexpr std::size_t kMaxSql = 120;
  text += sql.substr(0, kMaxSql);
  if (sql.size() > kMaxSql) text += "...";
  text += "]";
  return text;
}

}  // namespace

Statement::Statement(sqlite3* db, std::string_view sql, bool persistent) : db_(db) {
  const char* tail = nullptr;
  const unsigned flags = persistent ? SQLITE_PREPARE_PERSISTENT : 0;
  const int rc = sqlite3_prepare_v3(db, sql.data(), static_cast<int>(sql.size()), flags, &stmt_, &tail);
  if (rc != SQLITE_OK) throw_sqlite_error(db, rc, context_for("prepare", sql));
  if (stmt_ == nullptr) throw StoreError(StoreErrorKind::invalid_argument, context_for("prepare: empty statement", sql));
  const std::string_view rest(tail, static_cast<std::size_t>(sql.data() + sql.size() - tail));
  for (char c : rest) {
    if (!std::isspace(static_cast<unsigned char>(c))) {
      sqlite3_finalize(stmt_);
      stmt_ = nullptr;
      throw StoreError(StoreErrorKind::invalid_argument, context_for("prepare: more than one statement", sql));
    }
  }
}

Statement::~Statement() { sqlite3_finalize(stmt_); }

Statement::Statement(Statement&& other) noexcept
    : db_(std::exchange(other.db_, nullptr)), stmt_(std::exchange(other.stmt_, nullptr)) {}

Statement& Statement::operator=(Statement&& other) noexcept {
  if (this != &other) {
    sqlite3_finalize(stmt_);
    db_ = std::exchange(other.db_, nullptr);
    stmt_ = std::exchange(other.stmt_, nullptr);
  }
  return *this;
}

namespace {
void check_bind(sqlite3* db, int rc, sqlite3_stmt* stmt, int index) {
  if (rc != SQLITE_OK) {
    throw_sqlite_error(db, rc, context_for("bind parameter " + std::to_string(index), sqlite3_sql(stmt)));
  }
}
}  // namespace

Statement& Statement::bind_int(int index, std::int64_t value) {
  check_bind(db_, sqlite3_bind_int64(stmt_, index, value), stmt_, index);
  return *this;
}

Statement& Statement::bind_double(int index, double value) {
  check_bind(db_, sqlite3_bind_double(stmt_, index, value), stmt_, index);
  return *this;
}

Statement& Statement::bind_text(int index, std::string_view value) {
  // A non-null pointer even for empty text, otherwise SQLite would bind NULL.
  const char* data = value.empty() ? "" : value.data();
  check_bind(db_, sqlite3_bind_text64(stmt_, index, data, value.size(), SQLITE_STATIC, SQLITE_UTF8), stmt_, index);
  return *this;
}

Statement& Statement::bind_blob(int index, std::span<const std::uint8_t> value) {
  static const std::uint8_t empty = 0;
  const void* data = value.empty() ? &empty : static_cast<const void*>(value.data());
  check_bind(db_, sqlite3_bind_blob64(stmt_, index, data, value.size(), SQLITE_STATIC), stmt_, index);
  return *this;
}

Statement& Statement::bind_null(int index) {
  check_bind(db_, sqlite3_bind_null(stmt_, index), stmt_, index);
  return *this;
}

Statement& Statement::bind_optional_int(int index, const std::optional<std::int64_t>& value) {
  return value ? bind_int(index, *value) : bind_null(index);
}

Statement& Statement::bind_optional_double(int index, const std::optional<double>& value) {
  return value ? bind_double(index, *value) : bind_null(index);
}

Statement& Statement::bind_optional_text(int index, const std::optional<std::string_view>& value) {
  return value ? bind_text(index, *value) : bind_null(index);
}

bool Statement::step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  throw_sqlite_error(db_, rc, context_for("step", sqlite3_sql(stmt_)));
}

void Statement::run() {
  while (step()) {
  }
}

void Statement::reset() noexcept {
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
}

void Statement::rewind() noexcept { sqlite3_reset(stmt_); }

bool Statement::is_null(int column) const { return sqlite3_column_type(stmt_, column) == SQLITE_NULL; }

std::int64_t Statement::column_int(int column) const { return sqlite3_column_int64(stmt_, column); }

double Statement::column_double(int column) const { return sqlite3_column_double(stmt_, column); }

std::optional<double> Statement::column_optional_double(int column) const {
  if (is_null(column)) return std::nullopt;
  return column_double(column);
}

std::string_view Statement::column_text(int column) const {
  const auto* text = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, column));
  const int size = sqlite3_column_bytes(stmt_, column);
  return text == nullptr ? std::string_view{} : std::string_view(text, static_cast<std::size_t>(size));
}

std::span<const std::uint8_t> Statement::column_blob(int column) const {
  const auto* data = static_cast<const std::uint8_t*>(sqlite3_column_blob(stmt_, column));
  const int size = sqlite3_column_bytes(stmt_, column);
  return data == nullptr ? std::span<const std::uint8_t>{} : std::span<const std::uint8_t>(data, static_cast<std::size_t>(size));
}

std::string_view Statement::sql() const { return sqlite3_sql(stmt_); }

}  // namespace qprio::store
