#include "server/store/history_positions.h"

#include <string>
#include <string_view>
#include <unordered_map>

namespace qprio::store {

std::vector<std::size_t> history_result_positions(const NewCycle& cycle) {
  std::vector<std::size_t> history_result(cycle.histories.size(), kNoResult);
  std::unordered_map<std::string_view, std::size_t> position;
  for (std::size_t k = 0; k < cycle.histories.size(); ++k) {
    const std::string& name = cycle.histories[k].test;
    if (k < cycle.results.size() && cycle.results[k].test == name) {
      history_result[k] = k;
      continue;
    }
    if (position.empty()) {
      position.reserve(cycle.results.size());
      // emplace keeps the first result of a name, as the in-order case would.
      for (std::size_t i = 0; i < cycle.results.size(); ++i) position.emplace(cycle.results[i].test, i);
    }
    if (const auto it = position.find(name); it != position.end()) history_result[k] = it->second;
  }
  return history_result;
}

std::vector<std::size_t> results_without_history(const NewCycle& cycle, std::span<const std::size_t> history_results) {
  std::vector<char> with_history(cycle.results.size(), 0);
  for (const std::size_t r : history_results) {
    if (r != kNoResult) with_history[r] = 1;
  }
  std::vector<std::size_t> without;
  for (std::size_t k = 0; k < cycle.results.size(); ++k) {
    if (!with_history[k]) without.push_back(k);
  }
  return without;
}

}  // namespace qprio::store
