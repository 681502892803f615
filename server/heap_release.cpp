#include "server/heap_release.h"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace qprio::server {

void release_free_heap() noexcept {
#if defined(__GLIBC__)
  malloc_trim(0);
#endif
}

}  // namespace qprio::server
