#include "server/runtime/heap_policy.h"

#include <algorithm>
#include <climits>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace qprio::server {

void configure_heap(std::size_t retain_bytes) noexcept {
#if defined(__GLIBC__)
  // glibc refuses an mmap threshold above HEAP_MAX_SIZE / 2: 32 MiB with 64-bit pointers.
  constexpr int kLargestMmapThreshold = static_cast<int>(4u * 1024u * 1024u * sizeof(long));
  mallopt(M_MMAP_THRESHOLD, kLargestMmapThreshold);
  mallopt(M_TRIM_THRESHOLD, static_cast<int>(std::min<std::size_t>(retain_bytes, INT_MAX)));
#else
  (void)retain_bytes;
#endif
}

std::size_t free_heap_bytes() noexcept {
#if defined(__GLIBC__)
  return mallinfo2().fordblks;
#else
  return 0;
#endif
}

bool release_free_heap_beyond(std::size_t retain_bytes) noexcept {
#if defined(__GLIBC__)
  if (free_heap_bytes() <= retain_bytes) return false;
  malloc_trim(0);
  return true;
#else
  (void)retain_bytes;
  return false;
#endif
}

}  // namespace qprio::server
