// Prioritizer: everything qprio knows about one project (per-test history features and the
// pairwise Q-agent's model), the one code path shared by `qprio replay` and the daemon.
// A copyable value (the daemon learns on a copy and swaps it in after the commit). Not thread-safe:
// callers serialise writers; const methods may run concurrently with each other.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "core/tcp/agent_config.h"
#include "core/tcp/features.h"
#include "core/tcp/agent_model.h"
#include "core/tcp/result.h"

namespace qprio::tcp {

struct LearnReport {
  std::size_t ranked_tests = 0;   // non-skipped tests of the cycle
  std::size_t failures = 0;
  std::size_t pairs_trained = 0;
  double train_ms = 0.0;
};

class Prioritizer {
 public:
  explicit Prioritizer(AgentConfig config = {});

  // The order in which to run `tests`: a permutation of 0..tests.size()-1 (indices into `tests`).
  // Uses only what earlier cycles taught; tests never seen get the cold-start policy.
  // Deterministic for a given state; duplicates in `tests` are ranked like any other entry.
  std::vector<std::size_t> rank(std::span<const std::string> tests) const;

  // Learns from one finished, merged cycle: trains the agent on its verdicts (against the
  // features as they were before this cycle), then folds the cycle into the history features.
  LearnReport learn(std::span<const MergedResult> cycle);

  // Expected duration (seconds) of a test from its history; the cold-start estimate when unknown.
  double expected_duration(std::string_view test) const;
  // Median expected duration of the known tests (0 before any): the scale of Smith's-rule eps.
  double median_expected_duration() const noexcept;
  const TestHistory* history(std::string_view test) const;
  std::size_t known_tests() const noexcept;
  std::uint64_t cycles_seen() const noexcept;

  // Approximate heap bytes held (histories with their names and features, the agent's tables): what a cache
  // of prioritizers budgets with. O(known tests); counts capacities, not allocator overhead beyond one
  // node header per history.
  std::size_t memory_bytes() const noexcept;

  const AgentModel& model() const noexcept;
  const AgentConfig& config() const noexcept;

  // Rebuilds a prioritizer from persisted parts (the daemon's store).
  static Prioritizer restore(AgentModel model, std::vector<std::pair<std::string, TestHistory>> histories,
                             std::uint64_t cycles_seen);

 private:
  struct NameHash {
    using is_transparent = void;
    std::size_t operator()(std::string_view s) const noexcept { return std::hash<std::string_view>{}(s); }
  };
  using HistoryMap = std::unordered_map<std::string, TestHistory, NameHash, std::equal_to<>>;

  double cold_duration() const noexcept;
  void recount();  // the running totals below, from the histories (after restore)
  void update_median();

  AgentModel model_;
  HistoryMap histories_;
  std::uint64_t cycles_seen_ = 0;
  // Running totals over known tests, kept in step with histories_ so cold-start estimates stay O(1).
  std::size_t known_count_ = 0;
  double duration_sum_ = 0.0;  // of median_recent_duration()
  double median_duration_ = 0.0;  // refreshed once per learn()
};

}  // namespace qprio::tcp
