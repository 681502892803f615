// unix_time_ms: the wall-clock time the store stamps its rows with (created_at, updated_at), in
// milliseconds since the Unix epoch. Safe from any thread.
#pragma once

#include <chrono>
#include <cstdint>

namespace qprio::store {

inline std::int64_t unix_time_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace qprio::store
