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

struct HistoryKey {
  bool last_failed = false;
  std::uint32_t recent_failures = 0;
  double duration = 0.0;  // Prioritizer::expected_duration, the one duration key of every rule
};

std::vector<HistoryKey> keys_of(std::span<const std::string> tests, const tcp::Prioritizer& p) {
  std::vector<HistoryKey> keys;
  keys.reserve(tests.size());
  for (const std::string& t : tests) {
    const tcp::TestHistory* h = p.history(t);
    if (h == nullptr || !h->known()) {
      keys.push_back({});  // no duration is invented for a test never seen
    } else {
      keys.push_back(HistoryKey{h->last_failed(), h->failures_in_last(10), p.expected_duration(t)});
    }
  }
  return keys;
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

std::vector<std::size_t> last_failure_first_order(std::span<const std::string> tests, const tcp::Prioritizer& p) {
  const std::vector<HistoryKey> keys = keys_of(tests, p);
  std::vector<std::size_t> order = identity(tests.size());
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const HistoryKey& x = keys[a];
    const HistoryKey& y = keys[b];
    if (x.last_failed != y.last_failed) return x.last_failed;
    if (x.recent_failures != y.recent_failures) return x.recent_failures > y.recent_failures;
    if (x.duration != y.duration) return x.duration < y.duration;
    return tests[a] < tests[b];
  });
  return order;
}

std::vector<std::size_t> shortest_first_order(std::span<const std::string> tests, const tcp::Prioritizer& p) {
  const std::vector<HistoryKey> keys = keys_of(tests, p);
  std::vector<std::size_t> order = identity(tests.size());
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (keys[a].duration != keys[b].duration) return keys[a].duration < keys[b].duration;
    return tests[a] < tests[b];
  });
  return order;
}

}  // namespace qprio::replay
