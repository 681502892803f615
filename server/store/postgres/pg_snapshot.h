// The snapshot of a PostgresStore read: a pooled connection inside one REPEATABLE READ READ ONLY
// transaction, so every statement of the read sees the same committed state, as SQLite's reads do; and
// a read of one project, which finds the project's id inside that snapshot first.
// Thread-safe as PgPool: each call borrows its own connection for its duration.
#pragma once

#include <cstdint>
#include <string_view>
#include <type_traits>

#include "server/store/postgres/pg_connection.h"
#include "server/store/postgres/pg_pool.h"
#include "server/store/postgres/pg_rows.h"

namespace qprio::store::pg {

// read(connection) inside one snapshot; its answer, if any. A throw rolls the snapshot back.
template <class Read>
std::invoke_result_t<Read&, PgConnection&> in_snapshot(PgPool& pool, Read&& read) {
  auto lease = pool.acquire();
  PgTransaction snapshot(*lease, PgTransactionMode::snapshot);
  if constexpr (std::is_void_v<std::invoke_result_t<Read&, PgConnection&>>) {
    read(*lease);
    snapshot.commit();
  } else {
    auto out = read(*lease);
    snapshot.commit();
    return out;
  }
}

// read(connection, project id) inside one snapshot; an empty answer (Result{}: an empty optional or
// list) when there is no project named `project`.
template <class Read, class Result = std::invoke_result_t<Read&, PgConnection&, std::int64_t>>
Result read_project(PgPool& pool, std::string_view project, Read&& read) {
  return in_snapshot(pool, [&](PgConnection& c) -> Result {
    const auto project_id = find_project_id(c, project);
    if (!project_id) return Result{};
    return read(c, *project_id);
  });
}

}  // namespace qprio::store::pg
