// Translation of a failed SQLite call into a StoreError carrying SQLite's message and our context.
// Stateless functions; safe from any thread (reads only the given connection's last error).
#pragma once

#include <string_view>

#include "server/store/store_error.h"

struct sqlite3;

namespace qprio::store {

StoreErrorKind kind_of_sqlite_code(int code) noexcept;

// `db` may be null (e.g. when open itself failed before a handle existed).
[[noreturn]] void throw_sqlite_error(sqlite3* db, int code, std::string_view context);

}  // namespace qprio::store
