// Heap policy: free memory up to the retained bound stays with the allocator; beyond it, everything
// free goes back to the kernel. Needs glibc's allocator (the sanitizers bring their own, which
// mallinfo2 does not see), so the checks are skipped under them.
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "server/runtime/heap_policy.h"
#include "tests/support/sanitizers.h"

namespace qprio::server {
namespace {

// Allocates and frees `count` blocks of `bytes` (below the mmap threshold configure_heap sets, so they
// come from the heap), leaving their memory free in this thread's arena.
void allocate_and_free(std::size_t count, std::size_t bytes) {
  std::vector<std::unique_ptr<char[]>> blocks;
  blocks.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    blocks.push_back(std::make_unique<char[]>(bytes));
    blocks.back()[0] = 1;
  }
}

// 64 MiB allocated and freed under a 1 GiB trim threshold: free in this thread's arena when a test starts.
class HeapPolicyWithFreeMemory : public ::testing::Test {
 protected:
  void SetUp() override {
#if !defined(__GLIBC__)
    GTEST_SKIP() << "not glibc's allocator";
#endif
    if (qprio::testing::kSanitizerAllocator) GTEST_SKIP() << "the sanitizer's allocator, not glibc's";
    configure_heap(std::size_t{1} << 30);
    allocate_and_free(64, std::size_t{1} << 20);
    ASSERT_GE(free_heap_bytes(), std::size_t{48} << 20);  // most of the 64 MiB, kept
  }
};

TEST_F(HeapPolicyWithFreeMemory, FreeMemoryWithinTheBoundIsKept) {
  EXPECT_FALSE(release_free_heap_beyond(free_heap_bytes() + (std::size_t{1} << 30)));
  EXPECT_GE(free_heap_bytes(), std::size_t{48} << 20);
}

TEST_F(HeapPolicyWithFreeMemory, FreeMemoryBeyondTheBoundGoesBackToTheKernel) {
  EXPECT_TRUE(release_free_heap_beyond(std::size_t{8} << 20));
  // The freed blocks merged into the free top of the heap, which the release handed back.
  EXPECT_LT(free_heap_bytes(), std::size_t{48} << 20);
}

TEST(HeapPolicy, NothingFreeBeyondTheBoundReleasesNothing) {
  EXPECT_FALSE(release_free_heap_beyond(free_heap_bytes() + (std::size_t{1} << 40)));
}

}  // namespace
}  // namespace qprio::server
