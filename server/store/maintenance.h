// The typed values of the store's maintenance work, kept apart from the request path's rows:
// retention steps (pruning raw results), the cycles a model repair replays, and backup checks.
// Plain values; no shared state.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "server/store/records.h"

namespace qprio::store {

// What one retention transaction did for one project.
struct PruneStep {
  std::int64_t project_id = 0;   // 0 when the project does not exist (any more)
  std::uint64_t rows = 0;        // result rows deleted
  std::uint64_t cycles = 0;      // cycles that lost their results in this step
  std::uint64_t through_seq = 0; // every cycle up to this seq has been pruned
  bool done = true;              // nothing older than the newest N cycles is left to prune
};

// A project's raw history as the store still holds it, for rebuilding its model: the cycles that
// still have their results (retention removes the older ones), oldest first.
struct RetainedHistory {
  std::uint64_t cycles_without_results = 0;  // cycles pruned by retention (or posted empty)
  std::uint64_t model_version = 0;           // the stored model's version (0 without a model)
};

// The outcome of PRAGMA integrity_check and the schema checks on a database file (a backup).
struct DatabaseCheck {
  int schema_version = 0;         // PRAGMA user_version of the file
  int latest_schema_version = 0;  // the newest this binary knows (a restore migrates up to it)
  std::uint64_t projects = 0;
  std::uint64_t cycles = 0;
  std::uint64_t bytes = 0;  // size of the file
};

}  // namespace qprio::store
