// The naive way to write a cycle: every row its own transaction and a freshly prepared statement.
// Exists only as the baseline bench/store_bench.cpp measures Store::commit_cycle against; qpriod
// never calls it (it is neither atomic nor fast). Not thread-safe: one thread per connection.
#pragma once

#include "server/store/sqlite/connection.h"
#include "server/store/records.h"

namespace qprio::store {

// Writes the same rows as Store::commit_cycle (without the duplicate and version checks) on a
// migrated database.
void write_cycle_row_by_row(Connection& connection, const NewCycle& cycle);

}  // namespace qprio::store
