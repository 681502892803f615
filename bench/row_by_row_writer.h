// The naive way to write a cycle: every row its own transaction and a freshly prepared statement, the
// baseline store_bench measures Store::commit_cycle against (it is neither atomic nor fast; qpriod never
// writes this way). Not thread-safe: one thread per connection.
#pragma once

#include "server/store/records.h"
#include "server/store/sqlite/connection.h"

namespace qprio::store {

// Writes the same rows as Store::commit_cycle (without the duplicate and version checks) on a
// migrated database.
void write_cycle_row_by_row(Connection& connection, const NewCycle& cycle);

}  // namespace qprio::store
