// The project and cycle rows every SQLite read and write starts from: a project's id (found, or created
// by a write), its counts, its newest cycle's sequence number, and a committed cycle (with its
// evaluation) by project id and client id, read alike by the writer's in-transaction duplicate check and
// the readers.
// Not thread-safe: runs on the calling thread's own connection.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

#include "server/store/records.h"
#include "server/store/sqlite/connection.h"
#include "server/store/sqlite/statement.h"
#include "server/store/test_id_cache.h"

namespace qprio::store {

// Reads the kEvaluationColumns (evaluation_columns.h) starting at column `first`.
Evaluation read_evaluation(const Statement& s, int first);

// Reads the kCountsColumns (project_overview.h) starting at column 0.
ProjectCounts read_counts(const Statement& s);

std::optional<std::int64_t> find_project_id(Connection& connection, std::string_view project);
// The project's id and creation time, creating its row (stamped `now`) on first use. Inside the caller's
// write transaction.
CachedProject ensure_project(Connection& connection, std::string_view project, std::int64_t now);
// ensure_project's id.
std::int64_t ensure_project_row(Connection& connection, std::string_view project, std::int64_t now);
// The seq of the project's newest cycle; 0 without cycles.
std::uint64_t newest_seq(Connection& connection, std::int64_t project_id);
std::optional<StoredCycle> find_cycle_row(Connection& connection, std::int64_t project_id, std::string_view project,
                                          std::string_view client_id);

}  // namespace qprio::store
