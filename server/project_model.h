// ProjectModel: what qpriod has committed for one project — the trained tcp::Prioritizer (per-test
// histories plus the pairwise agent's tables) and the version it was committed as.
// An immutable value once published (shared as ProjectModelPtr); thread-safe to read concurrently.
#pragma once

#include <cstdint>
#include <memory>

#include "core/tcp/prioritizer.h"

namespace qprio::server {

struct ProjectModel {
  tcp::Prioritizer prioritizer;
  std::uint64_t version = 0;  // 0: no cycle committed yet
};

using ProjectModelPtr = std::shared_ptr<const ProjectModel>;

}  // namespace qprio::server
