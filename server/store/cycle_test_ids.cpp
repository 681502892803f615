#include "server/store/cycle_test_ids.h"

#include "server/store/history_positions.h"

namespace qprio::store {

CycleTestIds::CycleTestIds(TestIdCache& cache, const CachedProject& project, const NewCycle& cycle)
    : cache_(cache),
      project_(project),
      cycle_(cycle),
      results_(cycle.results.size()),
      history_results_(history_result_positions(cycle)),
      histories_(cycle.histories.size()) {
  std::vector<std::string_view> names;
  names.reserve(cycle.results.size());
  for (const auto& r : cycle.results) names.push_back(r.test);
  cached_results_ = cache_.find(project_, names, results_);
}

std::size_t CycleTestIds::known_histories() const noexcept {
  std::size_t known = 0;
  for (const std::int64_t id : histories_) known += id != 0 ? 1 : 0;
  return known;
}

void CycleTestIds::resolve_result(std::size_t k, std::int64_t id) {
  results_[k] = id;
  resolved(cycle_.results[k].test, id);
}

void CycleTestIds::assign_histories() {
  std::vector<std::string_view> names;
  std::vector<std::size_t> at;
  for (std::size_t k = 0; k < cycle_.histories.size(); ++k) {
    if (history_results_[k] != kNoResult) {
      histories_[k] = results_[history_results_[k]];
    } else {
      names.push_back(cycle_.histories[k].test);
      at.push_back(k);
    }
  }
  if (names.empty()) return;
  std::vector<std::int64_t> ids(names.size());
  cache_.find(project_, names, ids);
  for (std::size_t i = 0; i < names.size(); ++i) histories_[at[i]] = ids[i];
}

void CycleTestIds::resolve_history(std::size_t k, std::int64_t id) {
  histories_[k] = id;
  resolved(cycle_.histories[k].test, id);
}

void CycleTestIds::resolve_result_by_name(std::string_view name, std::int64_t id) {
  if (unknown_results_.empty()) {
    for (std::size_t k = 0; k < results_.size(); ++k) {
      if (results_[k] == 0) unknown_results_.emplace(cycle_.results[k].test, k);
    }
  }
  const auto it = unknown_results_.find(name);
  if (it == unknown_results_.end()) return;
  results_[it->second] = id;
  resolved(cycle_.results[it->second].test, id);
}

void CycleTestIds::resolved(std::string_view name, std::int64_t id) {
  resolved_names_.push_back(name);
  resolved_ids_.push_back(id);
}

void CycleTestIds::remember_committed() {
  if (!resolved_names_.empty()) cache_.remember(project_, resolved_names_, resolved_ids_);
}

}  // namespace qprio::store
