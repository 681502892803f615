// The steps of Store::commit_cycle that no backend does its own way: the cycle checked and its list
// columns built before any transaction opens (a cycle that cannot be written is refused before a lock
// is taken), the check that the cycle's model was trained from the committed one, and the outcome a
// commit returns. Pure functions; safe from any thread.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "server/store/records.h"

namespace qprio::store {

// A cycle's list columns as JSON text (file_list.h); empty: a NULL column.
struct CycleColumns {
  std::optional<std::string> changed_files;
  std::optional<std::string> change_failures;  // written only with changed files
  std::optional<std::string> executed_order;
};

// Checks the cycle (validate_new_cycle) and builds its list columns. Throws StoreError
// (invalid_argument) naming what cannot be written.
CycleColumns prepare_cycle_columns(const NewCycle& cycle);

// Throws StoreError (stale_version) when the cycle names the model version it was trained from
// (NewCycle::base_model_version) and `committed_version` (0: no model yet) is another one.
void check_model_version(const NewCycle& cycle, std::uint64_t committed_version);

// What commit_cycle returns for a cycle it wrote as number `seq` at `created_at_ms`.
CommitOutcome committed_outcome(const NewCycle& cycle, std::uint64_t seq, std::int64_t created_at_ms);

}  // namespace qprio::store
