// Heap policy: how much freed memory the daemon keeps for its next large request, and when it hands the
// rest back to the operating system. glibc returns memory to the kernel when a heap's free top passes
// the trim threshold; memory handed back is faulted in again, a page at a time, by the next request that
// needs it. A 100,000-test cycle touches about 100 MiB of transient memory (its 9 MB body, the typed
// request, merged results, the model copy it learns on, the rows it commits): returned after every such
// request, a fifth of the next one's time went to page faults (perf, docs/scaling.md). So up to
// --heap-retain-mib of free memory is kept; beyond it, release_free_heap_beyond returns everything free.
// configure_heap: call once in main before any thread starts. The others are thread-safe.
#pragma once

#include <cstddef>

namespace qprio::server {

// Sets glibc's trim threshold to `retain_bytes` and its mmap threshold to its largest value (32 MiB on
// 64-bit), so the vectors of a large request come from the heap and stay there when freed (below the
// threshold glibc maps and unmaps each one). A no-op without glibc.
void configure_heap(std::size_t retain_bytes) noexcept;

// Bytes the allocator holds free in all its arenas (glibc's mallinfo2 fordblks); 0 without glibc.
std::size_t free_heap_bytes() noexcept;

// Hands every free page back to the kernel (malloc_trim) when more than `retain_bytes` are held free;
// returns whether it did. Walks every arena: call after large requests only.
bool release_free_heap_beyond(std::size_t retain_bytes) noexcept;

}  // namespace qprio::server
