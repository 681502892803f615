// Whether this build runs under a sanitizer that replaces the C allocator (ASan, TSan, MSan): glibc's
// malloc statistics and trimming then see none of the program's memory, so checks of them are skipped.
#pragma once

namespace qprio::testing {

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
inline constexpr bool kSanitizerAllocator = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
inline constexpr bool kSanitizerAllocator = true;
#else
inline constexpr bool kSanitizerAllocator = false;
#endif
#else
inline constexpr bool kSanitizerAllocator = false;
#endif

}  // namespace qprio::testing
