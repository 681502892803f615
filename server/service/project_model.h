// ProjectModel: what qpriod has committed for one project — the trained tcp::Prioritizer (per-test
// histories plus the pairwise agent's tables) and the version it was committed as.
// An immutable value once published (shared as ProjectModelPtr); thread-safe to read concurrently.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

#include "core/tcp/prioritizer.h"

namespace qprio::server {

// The change evidence's blob grows to megabytes (ChangeEvidence bounds it at a million links), too much
// to rewrite with every cycle: it is stored as a checkpoint every this many cycles that taught it
// something, and each cycle in between keeps what it taught on its own row (changed files and failing
// test ids), which a load replays onto the checkpoint (store::ProjectState::change_log).
inline constexpr std::uint32_t kEvidenceCheckpointCycles = 32;

// The agent's model is stored the same way, for the same reason at a smaller scale: its blob (70-130 KB
// on a project of 1,000 tests) is written whole as a checkpoint now and then, and each cycle in between
// keeps on its row the delta of what its training changed (tcp::AgentModel::delta_bytes, a few KB), which
// a load applies to the checkpoint oldest first. A commit writes a new checkpoint once the deltas since
// the last one would reach kModelDeltaShare times its size, or count kMaxModelDeltas: so a load reads at
// most about three blobs' worth and applies a bounded number of deltas, and a commit in between writes
// what one cycle taught instead of the whole model.
inline constexpr std::size_t kModelDeltaShare = 2;
inline constexpr std::uint32_t kMaxModelDeltas = 64;

struct ProjectModel {
  tcp::Prioritizer prioritizer;
  std::uint64_t version = 0;  // 0: no cycle committed yet
  // Cycles that taught the change evidence since its stored checkpoint (replayed from their rows on load).
  std::uint32_t evidence_pending = 0;
  // The stored model checkpoint's size (0: none stored yet) and the deltas committed after it.
  std::size_t model_checkpoint_bytes = 0;
  std::size_t model_delta_bytes = 0;
  std::uint32_t model_deltas = 0;
};

// Whether the commit after `base` writes the whole model as a checkpoint instead of a delta of
// `delta_bytes` bytes: with no checkpoint stored, once the deltas since it would outgrow the bounds, or
// when the delta is more than half the model's size (a cycle of 100,000 tests changes most states:
// storing such a delta saves little and makes the next checkpoint come sooner).
// The longest delta worth storing after `base`: half the model (0: none, no checkpoint stored yet).
inline std::size_t model_delta_limit(const ProjectModel& base) noexcept { return base.model_checkpoint_bytes / 2; }
inline bool model_checkpoint_due(const ProjectModel& base, std::size_t delta_bytes) noexcept {
  return base.model_checkpoint_bytes == 0 || base.model_deltas + 1 > kMaxModelDeltas ||
         delta_bytes > model_delta_limit(base) ||
         base.model_delta_bytes + delta_bytes > kModelDeltaShare * base.model_checkpoint_bytes;
}

using ProjectModelPtr = std::shared_ptr<const ProjectModel>;

}  // namespace qprio::server
