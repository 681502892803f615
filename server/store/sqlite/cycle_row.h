// Reading a committed cycle (with its evaluation) by project id and client id; shared by the writer's
// in-transaction duplicate check and the readers' find_cycle.
// Not thread-safe: runs on the calling thread's own connection.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

#include "server/store/sqlite/statement.h"

#include "server/store/sqlite/connection.h"
#include "server/store/records.h"

namespace qprio::store {

// The columns of an evaluation row (table alias e), in the order read_evaluation expects them.
inline constexpr std::string_view kEvaluationColumns =
    "e.apfd, e.apfdc, e.nrpa, e.source, e.first_failure_seconds, e.baseline, e.baseline_apfd, e.baseline_apfdc,"
    " e.baseline_nrpa, e.baseline_first_failure_seconds, e.change_moved_order";
// Reads the kEvaluationColumns starting at column `first`.
Evaluation read_evaluation(const Statement& s, int first);

std::optional<std::int64_t> find_project_id(Connection& connection, std::string_view project);
std::optional<StoredCycle> find_cycle_row(Connection& connection, std::int64_t project_id, std::string_view project,
                                          std::string_view cycle_id);

}  // namespace qprio::store
