// comparator_sort: a deterministic, stable bottom-up merge sort of indices driven by an arbitrary "a runs
// before b" predicate. It terminates in O(n log n) calls and returns a permutation even when the predicate
// is not transitive (a learned preference need not be). Pure; thread-safe.
#pragma once

#include <cstddef>
#include <numeric>
#include <vector>

namespace qprio::tcp {

// Returns a permutation of 0..n-1. `before(a, b)` true means a must precede b; when false, the merge keeps
// the element of the left run first, so equal elements stay in index order.
template <class Before>
std::vector<std::size_t> comparator_sort(std::size_t n, Before&& before) {
  std::vector<std::size_t> order(n), buffer(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  for (std::size_t width = 1; width < n; width *= 2) {
    for (std::size_t lo = 0; lo < n; lo += 2 * width) {
      const std::size_t mid = std::min(lo + width, n), hi = std::min(lo + 2 * width, n);
      std::size_t i = lo, j = mid, k = lo;
      while (i < mid && j < hi) buffer[k++] = before(order[j], order[i]) ? order[j++] : order[i++];
      while (i < mid) buffer[k++] = order[i++];
      while (j < hi) buffer[k++] = order[j++];
    }
    order.swap(buffer);
  }
  return order;
}

}  // namespace qprio::tcp
