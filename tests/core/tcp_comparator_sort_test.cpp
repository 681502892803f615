#include "core/tcp/comparator_sort.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>

#include "core/rl/rng.h"

namespace qprio::tcp {
namespace {

bool is_permutation_of_n(const std::vector<std::size_t>& p, std::size_t n) {
  std::vector<std::size_t> sorted = p;
  std::sort(sorted.begin(), sorted.end());
  std::vector<std::size_t> ids(n);
  std::iota(ids.begin(), ids.end(), std::size_t{0});
  return sorted == ids;
}

TEST(ComparatorSort, SortsByATransitivePredicateStably) {
  const std::vector<int> keys = {5, 1, 4, 1, 5, 9, 2, 6, 5, 3};
  const auto order = comparator_sort(keys.size(), [&](std::size_t a, std::size_t b) { return keys[a] < keys[b]; });
  ASSERT_TRUE(is_permutation_of_n(order, keys.size()));
  for (std::size_t k = 1; k < order.size(); ++k) {
    ASSERT_LE(keys[order[k - 1]], keys[order[k]]);
    if (keys[order[k - 1]] == keys[order[k]]) {
      EXPECT_LT(order[k - 1], order[k]);
    }
  }
}

TEST(ComparatorSort, NonTransitivePreferenceStillGivesAPermutation) {
  // Rock-paper-scissors on index mod 3: every element beats one and loses to another.
  for (std::size_t n : {0u, 1u, 2u, 3u, 7u, 64u, 1000u}) {
    std::size_t calls = 0;
    const auto order = comparator_sort(n, [&](std::size_t a, std::size_t b) {
      ++calls;
      return (a % 3 + 1) % 3 == b % 3;
    });
    EXPECT_TRUE(is_permutation_of_n(order, n));
    std::size_t log2n = 0;
    while ((std::size_t{1} << log2n) < n) ++log2n;
    EXPECT_LE(calls, n * log2n);
  }
}

TEST(ComparatorSort, RandomPredicateTerminatesWithAPermutation) {
  rl::Rng rng(11);
  const auto order = comparator_sort(513, [&](std::size_t, std::size_t) { return rng.below(2) == 1; });
  EXPECT_TRUE(is_permutation_of_n(order, 513));
}

TEST(ComparatorSort, DeterministicForTheSamePredicate) {
  auto pred = [](std::size_t a, std::size_t b) { return (a * 7919) % 13 < (b * 7919) % 13 || (a ^ b) == 5; };
  EXPECT_EQ(comparator_sort(300, pred), comparator_sort(300, pred));
}

}  // namespace
}  // namespace qprio::tcp
