// HistoryPages: a prioritizer's per-test histories by test id, in fixed pages of histories shared
// copy-on-write between copies (as rl::PagedQTable shares its pages). The daemon learns each cycle on a
// copy of the published prioritizer: the copy shares every page and clones only the pages the cycle
// writes, and no single allocation is as large as all histories together (glibc raises its mmap threshold
// to the size of the largest block freed, after which it keeps the large transient buffers of later
// requests).
// Thread-safety: const methods may run concurrently on one table and on tables sharing pages; a non-const
// method needs exclusive access to its own table only (a shared page is cloned before it is written).
#pragma once

#include <algorithm>
#include <cstddef>
#include <memory>
#include <vector>

#include "core/tcp/test_history.h"

namespace qprio::tcp {

class HistoryPages {
 public:
  static constexpr std::size_t kPageHistories = 256;

  std::size_t size() const noexcept { return size_; }
  const TestHistory& operator[](std::size_t id) const noexcept {
    return (*pages_[id / kPageHistories])[id % kPageHistories];
  }
  // Writable history of id < size(): its page is cloned first when another table shares it.
  TestHistory& write(std::size_t id) {
    std::shared_ptr<Page>& page = pages_[id / kPageHistories];
    if (page.use_count() > 1) page = std::make_shared<Page>(*page);
    return (*page)[id % kPageHistories];
  }
  // Grows to n histories, the new ones empty (TestHistory{}); never shrinks. A page holds only the
  // histories it has (a project of 5 tests does not pay for 256).
  void grow_to(std::size_t n) {
    if (n <= size_) return;
    pages_.reserve((n + kPageHistories - 1) / kPageHistories);
    if (size_ % kPageHistories != 0) {  // fill up the last page (cloned first when shared)
      std::shared_ptr<Page>& last = pages_.back();
      if (last.use_count() > 1) last = std::make_shared<Page>(*last);
      last->resize(std::min(kPageHistories, last->size() + (n - size_)));
    }
    for (std::size_t have = pages_.size() * kPageHistories; have < n; have += kPageHistories)
      pages_.push_back(std::make_shared<Page>(std::min(kPageHistories, n - have)));
    size_ = n;
  }
  // Calls f(history) for ids 0 .. size()-1 in order.
  template <class F>
  void for_each(F&& f) const {
    for (std::size_t id = 0; id < size_; ++id) f((*this)[id]);
  }
  // Heap bytes of the pages (shared pages counted in full), the directory and the features' lists.
  std::size_t memory_bytes() const noexcept;

 private:
  using Page = std::vector<TestHistory>;  // kPageHistories, the last one up to that many
  std::vector<std::shared_ptr<Page>> pages_;
  std::size_t size_ = 0;
};

}  // namespace qprio::tcp
