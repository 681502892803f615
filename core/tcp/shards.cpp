#include "core/tcp/shards.h"

#include <algorithm>
#include <functional>
#include <utility>

#include "core/util/fnv1a.h"

namespace qprio::tcp {

double unknown_duration(std::span<const std::optional<double>> durations) {
  std::vector<double> known;
  known.reserve(durations.size());
  for (const auto& d : durations)
    if (d) known.push_back(*d);
  if (known.empty()) return 1.0;
  // The lower middle: an actual test's duration, and deterministic without averaging.
  const auto mid = known.begin() + static_cast<std::ptrdiff_t>((known.size() - 1) / 2);
  std::nth_element(known.begin(), mid, known.end());
  return *mid;
}

std::vector<Shard> deal_shards(std::span<const std::optional<double>> durations, std::size_t shards) {
  std::vector<Shard> out(std::max<std::size_t>(shards, 1));
  for (auto& s : out) s.tests.reserve(durations.size() / out.size() + 1);
  const double unknown = unknown_duration(durations);
  // A min-heap of (expected seconds, shard index): the top is the least loaded shard, the lowest index
  // among equals (pairs compare the index second). O(n log N) for n tests.
  using Load = std::pair<double, std::size_t>;
  std::vector<Load> heap;
  heap.reserve(out.size());
  for (std::size_t k = 0; k < out.size(); ++k) heap.emplace_back(0.0, k);
  const auto later = std::greater<Load>();
  std::make_heap(heap.begin(), heap.end(), later);
  for (std::size_t i = 0; i < durations.size(); ++i) {
    std::pop_heap(heap.begin(), heap.end(), later);
    Load& least = heap.back();
    Shard& shard = out[least.second];
    shard.tests.push_back(i);
    shard.expected_seconds += durations[i].value_or(unknown);
    least.first = shard.expected_seconds;
    std::push_heap(heap.begin(), heap.end(), later);
  }
  return out;
}

std::size_t stable_shard(std::string_view test, std::size_t shards) noexcept {
  util::Fnv1a64 h;
  h.add(test.data(), test.size());
  return static_cast<std::size_t>(h.value() % std::max<std::size_t>(shards, 1));
}

}  // namespace qprio::tcp
