// Replay: the prequential evaluation (rank, score, then learn each cycle) of the Prioritizer, with baselines.
// Each call owns its Prioritizer and shares nothing: concurrent calls are safe; the observer runs on the caller's thread.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "core/replay/dataset.h"
#include "core/tcp/agent_config.h"
#include "core/tcp/metrics.h"

namespace qprio::replay {

enum class Ranker : std::uint8_t {
  agent,
  optimal,
  random,
  last_failure_first,
  shortest_first,
  latest_failure,
  smith_rule,
  own_file_changed  // the tests whose own file changed first, then latest_failure (change_rules.h)
};
inline constexpr std::size_t kRankerCount = 8;
inline constexpr std::array<Ranker, kRankerCount> kRankers = {
    Ranker::agent,          Ranker::optimal,        Ranker::random,     Ranker::last_failure_first,
    Ranker::shortest_first, Ranker::latest_failure, Ranker::smith_rule, Ranker::own_file_changed};
std::string_view to_string(Ranker r) noexcept;

using RankerScores = std::array<tcp::CycleScores, kRankerCount>;  // indexed by Ranker

// Recall within the first k tests: of a failing cycle's failing tests, the share an order put among its
// first k. At 120, 240 and 480 tests, and at 10% and 25% of the cycle's tests (rounded up).
inline constexpr std::array<std::size_t, 3> kRecallCounts = {120, 240, 480};
inline constexpr std::array<double, 2> kRecallShares = {0.10, 0.25};
inline constexpr std::size_t kRecallPoints = kRecallCounts.size() + kRecallShares.size();
using RecallAt = std::array<double, kRecallPoints>;  // counts first, then shares
// The recall of an order (indices into outcomes); empty when no test failed.
std::optional<RecallAt> recall_at(std::span<const tcp::RankedOutcome> outcomes, std::span<const std::size_t> order);
// Its name in the JSON: "120", "240", "480", "10%", "25%".
std::string recall_point_name(std::size_t point);

struct CycleRecord {
  std::size_t index = 0;     // 0-based position in the file's cycle order
  std::string cycle;         // the file's cycle key
  std::size_t rows = 0;      // raw rows, retries included
  std::size_t merged = 0;    // distinct tests after merging retries, skipped ones included
  std::size_t tests = 0;     // ranked tests (merged, not skipped)
  std::size_t failures = 0;  // failing tests among the ranked ones
  RankerScores scores;
  double rank_ms = 0.0;   // Prioritizer::rank
  double train_ms = 0.0;  // Prioritizer::learn (training plus the history update)
};

struct TimingSummary {
  double median = 0.0;
  double p99 = 0.0;
};

struct ReplaySummary {
  std::size_t cycles = 0;
  std::size_t cycles_with_failures = 0;  // cycles with at least one failing ranked test
  std::size_t tests = 0;                 // distinct test names in the file
  std::size_t rows = 0;
  std::size_t merged_rows = 0;  // sum over cycles of the merged entries
  double seconds = 0.0;         // wall time of the replay loop
  TimingSummary train_ms_per_cycle;
  TimingSummary rank_ms_per_cycle;
  std::array<tcp::MetricMeans, kRankerCount> means;  // indexed by Ranker
  // Mean recall_at over the cycles with failures, per ranker.
  std::array<RecallAt, kRankerCount> recall{};
  std::size_t cycles_with_changes = 0;  // cycles whose change listed at least one file

  const tcp::MetricMeans& of(Ranker r) const { return means[static_cast<std::size_t>(r)]; }
};

struct ReplayOptions {
  // Seeds the agent (overrides agent.seed) and, through a derived stream, the random baseline.
  std::uint64_t seed = 1;
  tcp::AgentConfig agent{};
  // Off: every cycle's changed files are ignored (the history-only figures of a history with changes).
  bool read_changes = true;
};

// Called after each cycle is scored and learned; `total` is the number of cycles.
using CycleObserver = std::function<void(const CycleRecord& record, std::size_t total)>;

// Runs the whole history. Throws tcp::ConfigError for an invalid agent configuration.
ReplaySummary replay(const Dataset& dataset, const ReplayOptions& options, const CycleObserver& observer = {});

}  // namespace qprio::replay
