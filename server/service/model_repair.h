// Model repair: a project whose stored model or test-history blob cannot be decoded is rebuilt from
// the raw results the store still holds (replayed oldest first through a fresh tcp::Prioritizer),
// and the rebuilt model and histories replace the unreadable ones, so the project answers again
// instead of failing forever; an undecodable change-evidence blob is one such case, its evidence rebuilt
// from the stored cycles' changed files (a result's reported `file` is not stored with the raw results,
// so rebuilt histories know a test's file only from a path-like id). With retention (--retain-cycles N) only the newest N cycles still have
// results: the rebuilt model has learned those cycles only, and the log line says how many it had.
// Thread-safe: the store serialises the write, and the write happens only if the stored model
// version is still the one found unreadable (two concurrent repairs write once).
#pragma once

#include <string>
#include <string_view>

#include "server/service/project_model.h"

namespace qprio::store {
class Store;
}

namespace qprio::server {

// Rebuilds `project`'s model from its stored results, writes it back (as the next model version) and
// returns it; nullptr for an unknown project. `reason` (the decode error) goes to the log line.
// Throws store::StoreError when the store cannot be read or written.
ProjectModelPtr repair_project_model(store::Store& store, std::string_view project, const std::string& reason);

}  // namespace qprio::server
