// ProjectModel: what qpriod has committed for one project — the trained tcp::Prioritizer (per-test
// histories plus the pairwise agent's tables) and the version it was committed as.
// An immutable value once published (shared as ProjectModelPtr); thread-safe to read concurrently.
#pragma once

#include <cstdint>
#include <memory>

#include "core/tcp/prioritizer.h"

namespace qprio::server {

// The change evidence's blob grows to megabytes (ChangeEvidence bounds it at a million links), too much
// to rewrite with every cycle: it is stored as a checkpoint every this many cycles that taught it
// something, and each cycle in between keeps what it taught on its own row (changed files and failing
// test ids), which a load replays onto the checkpoint (store::ProjectState::change_log).
inline constexpr std::uint32_t kEvidenceCheckpointCycles = 32;

struct ProjectModel {
  tcp::Prioritizer prioritizer;
  std::uint64_t version = 0;  // 0: no cycle committed yet
  // Cycles that taught the change evidence since its stored checkpoint (replayed from their rows on load).
  std::uint32_t evidence_pending = 0;
};

using ProjectModelPtr = std::shared_ptr<const ProjectModel>;

}  // namespace qprio::server
