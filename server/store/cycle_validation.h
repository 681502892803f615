// The checks a NewCycle passes before any backend opens a transaction for it: what neither schema's
// CHECK constraints can see (non-finite numbers, a failure count that disagrees with the results).
// Pure function; safe from any thread.
#pragma once

#include "server/store/records.h"

namespace qprio::store {

// Throws StoreError(invalid_argument) naming the first value that breaks a rule.
void validate_new_cycle(const NewCycle& cycle);

}  // namespace qprio::store
