// comparator_sort: a deterministic, stable bottom-up merge sort driven by an arbitrary "a runs before b"
// predicate. It terminates in O(n log n) calls and returns a permutation even when the predicate is not
// transitive (a learned preference need not be). Pure; thread-safe.
#pragma once

#include <algorithm>
#include <cstddef>
#include <numeric>
#include <utility>
#include <vector>

namespace qprio::tcp {

// Sorts `items` in place by the merge sort below; `before(x, y)` true means x must precede y. The one
// definition of the merge: every order it gives depends only on the answers of `before`, so sorting the
// items themselves (flat keys, read in sequence) gives the order sorting their indices would.
template <class T, class Before>
void comparator_sort_items(std::vector<T>& items, Before&& before) {
  const std::size_t n = items.size();
  std::vector<T> buffer(n);
  for (std::size_t width = 1; width < n; width *= 2) {
    for (std::size_t lo = 0; lo < n; lo += 2 * width) {
      const std::size_t mid = std::min(lo + width, n), hi = std::min(lo + 2 * width, n);
      std::size_t i = lo, j = mid, k = lo;
      while (i < mid && j < hi) buffer[k++] = before(items[j], items[i]) ? items[j++] : items[i++];
      while (i < mid) buffer[k++] = items[i++];
      while (j < hi) buffer[k++] = items[j++];
    }
    items.swap(buffer);
  }
}

// Returns a permutation of 0..n-1. `before(a, b)` true means a must precede b; when false, the merge keeps
// the element of the left run first, so equal elements stay in index order.
template <class Before>
std::vector<std::size_t> comparator_sort(std::size_t n, Before&& before) {
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  comparator_sort_items(order, [&](std::size_t a, std::size_t b) { return before(a, b); });
  return order;
}

}  // namespace qprio::tcp
