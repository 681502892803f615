// Reading a committed cycle (with its evaluation) by project id and client id; shared by the writer's
// in-transaction duplicate check and the readers' find_cycle.
// Not thread-safe: runs on the calling thread's own connection.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

#include "server/store/connection.h"
#include "server/store/records.h"

namespace qprio::store {

std::optional<std::int64_t> find_project_id(Connection& connection, std::string_view project);
std::optional<StoredCycle> find_cycle_row(Connection& connection, std::int64_t project_id, std::string_view project,
                                          std::string_view cycle_id);

}  // namespace qprio::store
