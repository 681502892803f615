#include "core/replay/baselines.h"

#include <algorithm>
#include <numeric>

namespace qprio::replay {

namespace {

std::vector<std::size_t> identity(std::size_t n) {
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  return order;
}

}  // namespace

std::vector<std::size_t> optimal_order(std::span<const tcp::RankedOutcome> outcomes) {
  std::vector<std::size_t> order = identity(outcomes.size());
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (outcomes[a].failed != outcomes[b].failed) return outcomes[a].failed;
    return outcomes[a].duration < outcomes[b].duration;
  });
  return order;
}

std::vector<std::size_t> random_order(std::size_t n, rl::Rng& rng) {
  std::vector<std::size_t> order = identity(n);
  for (std::size_t i = n; i > 1; --i) std::swap(order[i - 1], order[rng.below(i)]);
  return order;
}

}  // namespace qprio::replay
