// ModelCacheStats: a snapshot of the model cache's size and traffic, for /metrics. A plain value.
#pragma once

#include <cstddef>
#include <cstdint>

namespace qprio::server {

struct ModelCacheStats {
  std::size_t bytes = 0;      // approximate heap bytes of the cached models (tcp::Prioritizer::memory_bytes)
  std::size_t max_bytes = 0;  // the bound (--cache-mib); 0 = unbounded
  std::size_t projects = 0;   // projects whose model is in memory
  std::uint64_t hits = 0;     // lookups served from memory
  std::uint64_t misses = 0;   // lookups that went to the store
  std::uint64_t evictions = 0;
};

}  // namespace qprio::server
