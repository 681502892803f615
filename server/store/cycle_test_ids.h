// CycleTestIds: the test ids one commit_cycle writes a cycle's results and histories by, the same way on
// both backends: first from the TestIdCache (the ids committed before), then whatever the backend's
// transaction looked up or created for the names the cache did not know; once the transaction has
// committed, those enter the cache (never an id of a transaction that may still roll back).
// Not thread-safe: one commit's, used on the committing thread (the TestIdCache itself is thread-safe).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "server/store/records.h"
#include "server/store/test_id_cache.h"

namespace qprio::store {

class CycleTestIds {
 public:
  // Looks the names of the cycle's results up in `cache`. `cycle` and `cache` must outlive this.
  CycleTestIds(TestIdCache& cache, const CachedProject& project, const NewCycle& cycle);
  CycleTestIds(const CycleTestIds&) = delete;
  CycleTestIds& operator=(const CycleTestIds&) = delete;

  // Per result: its test's id; 0 while it is unknown (not cached, not resolved).
  std::span<const std::int64_t> results() const noexcept { return results_; }
  // How many results the cache knew.
  std::size_t cached_results() const noexcept { return cached_results_; }
  // Per history: the index of the result of the same test, or kNoResult (history_positions.h).
  std::span<const std::size_t> history_results() const noexcept { return history_results_; }
  // Per history: its result's test id when it has a result, else its cached id; 0 while unknown. Set by
  // assign_histories.
  std::span<const std::int64_t> histories() const noexcept { return histories_; }
  // How many histories have an id.
  std::size_t known_histories() const noexcept;

  // Result k's test was looked up or created by the transaction.
  void resolve_result(std::size_t k, std::int64_t id);
  // Once the results have the ids they will have: each history takes its result's id, and a history of
  // a test without a result in the cycle the cache's.
  void assign_histories();
  // History k's test (one without a result in the cycle) was looked up or created by the transaction.
  void resolve_history(std::size_t k, std::int64_t id);
  // The result of the test named `name` (one whose id was unknown) has id `id`, as the transaction
  // answered it by name; a name of no such result is ignored.
  void resolve_result_by_name(std::string_view name, std::int64_t id);

  // Call once the transaction committed: every id resolved through this object enters the cache.
  void remember_committed();

 private:
  TestIdCache& cache_;
  const CachedProject project_;
  const NewCycle& cycle_;
  std::vector<std::int64_t> results_;
  std::size_t cached_results_ = 0;
  std::vector<std::size_t> history_results_;
  std::vector<std::int64_t> histories_;
  std::unordered_map<std::string_view, std::size_t> unknown_results_;  // by name; built on first use
  std::vector<std::string_view> resolved_names_;
  std::vector<std::int64_t> resolved_ids_;

  void resolved(std::string_view name, std::int64_t id);
};

}  // namespace qprio::store
