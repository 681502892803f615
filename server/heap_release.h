// release_free_heap: hands the allocator's free memory back to the operating system. A large request body
// (a 100,000-test cycle is ~9 MB of JSON, and its parse tree and the model copy several times that) is
// served by whichever worker thread took the connection, and glibc keeps each thread's freed memory in
// that thread's arena: without this, RSS grows towards (workers x largest request) and stays there.
// Thread-safe (malloc_trim locks each arena); costs a few milliseconds, so call it after large requests only.
#pragma once

#include <cstddef>

namespace qprio::server {

// Bodies at least this large are followed by a release.
inline constexpr std::size_t kReleaseAfterBodyBytes = 256u << 10;  // a 10,000-test cycle is ~0.9 MB

void release_free_heap() noexcept;

}  // namespace qprio::server
