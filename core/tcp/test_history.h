// TestHistory: what earlier cycles say about one test (verdict bits, failure recency, flakiness, durations,
// latest user features), updated in O(1) per test per cycle. Plain copyable data; no shared state.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/tcp/result.h"

namespace qprio::tcp {

struct TestHistory {
  // Bumped whenever the meaning or the byte layout of a field changes. Version 2 adds flaky_failures,
  // version 3 the fault fields and last_result_cycle. Older blobs still read: flaky_failures 0 (version 1
  // did not count them); the fault fields copied from the failure fields (they did not tell flaky
  // failures apart, so those count as faults until they age out of the recency window); and
  // last_result_cycle from last_cycle (a skip after the last run is not known until the next result).
  // Version 4 adds file (older blobs: no file known). Version 5 adds errors (older blobs: 0, so no
  // test of theirs counts as only ever errored).
  static constexpr std::uint8_t kFormatVersion = 5;
  // Weight of the newest run in the exponentially averaged duration.
  static constexpr double kDurationSmoothing = 0.3;
  // Per-run decay of the discounted failure counts: a failure ~3 runs old weighs half a fresh one.
  static constexpr double kFailureDecay = 0.8;

  std::uint32_t runs = 0;            // cycles in which it ran (skips excluded)
  std::uint32_t failures = 0;        // cycles in which it failed
  std::uint32_t flips = 0;           // verdict changes between consecutive runs
  std::uint32_t flaky_runs = 0;      // cycles whose retries disagreed
  // Cycles in which it failed while its reruns disagreed (or the run came marked flaky): failures that
  // are evidence of flakiness rather than of a fault. <= failures and <= flaky_runs.
  std::uint32_t flaky_failures = 0;
  std::uint32_t streak = 0;          // length of the current run of equal verdicts (>= 1 once it ran)
  std::uint32_t skips = 0;
  // Cycles in which its verdict was error (<= failures): an id that only ever errored is a collection
  // error (a module that failed to import) rather than a test.
  std::uint32_t errors = 0;
  std::uint64_t verdict_bits = 0;    // bit k set: failed k runs ago (bit 0 = the last run)
  std::uint64_t first_cycle = 0;     // cycle index of the first run
  std::uint64_t last_cycle = 0;      // cycle index of the last run
  // Cycle index of the last result of any verdict, skipped included; empty before the first, and empty
  // for a test that was only ever skipped when its blob predates version 3 (those did not know it).
  std::optional<std::uint64_t> last_result_cycle;
  std::optional<std::uint64_t> last_failure_cycle;
  std::optional<std::uint32_t> last_failure_run;  // run number (1-based) of the last failure
  double decayed_failures = 0.0;     // sum of kFailureDecay^age over failed runs
  double decayed_runs = 0.0;         // sum of kFailureDecay^age over all runs
  // The same recency signals over real failures only (MergedResult::real_failure: a flaky failure is a
  // pass here). The ranker reads these; the failure fields above describe the test as recorded.
  std::uint64_t fault_bits = 0;      // bit k set: failed for real k runs ago
  std::optional<std::uint32_t> last_fault_run;  // run number (1-based) of the last real failure
  double decayed_faults = 0.0;       // sum of kFailureDecay^age over runs that failed for real
  double last_duration = 0.0;
  double ewma_duration = 0.0;
  double recent_durations[3] = {0.0, 0.0, 0.0};  // ring buffer of the last three durations
  FeatureList features;              // latest value of each user feature
  // The test's source file (repository-relative) as its latest result that named one said; empty when no
  // result did. What "its own file changed" is matched against first (core/tcp/test_file.h).
  std::string file;

  // Folds one merged result of cycle `cycle` into the history. Skipped results only refresh features.
  void observe(const MergedResult& result, std::uint64_t cycle);

  bool known() const noexcept { return runs > 0; }
  // Recorded only as skipped: known to the project, never run.
  bool skipped_only() const noexcept { return runs == 0 && skips > 0; }
  // Every run errored (never passed or failed as a real test): a collection error's id, once its version 5
  // history knows it.
  bool only_errored() const noexcept { return runs > 0 && errors == runs; }
  bool last_failed() const noexcept { return runs > 0 && (verdict_bits & 1u) != 0; }
  // Failures among the last k runs, k <= 64.
  std::uint32_t failures_in_last(unsigned k) const noexcept;
  // Runs since the last failure (1 = the last run failed); empty when it never failed.
  std::optional<std::uint32_t> runs_since_failure() const noexcept;
  // Cycles between the last failure and `now` (the index of the cycle about to run).
  std::optional<std::uint64_t> cycles_since_failure(std::uint64_t now) const noexcept;
  std::uint64_t age(std::uint64_t now) const noexcept { return runs ? now - first_cycle : 0; }
  // Failures not explained by flakiness (failures - flaky_failures).
  std::uint32_t real_failures() const noexcept { return failures - flaky_failures; }
  // The ranker's view: the last run failed for real; real failures among the last k runs (k <= 64);
  // runs since the last real failure (1 = the last run), empty when it never failed for real.
  bool last_run_faulted() const noexcept { return runs > 0 && (fault_bits & 1u) != 0; }
  std::uint32_t faults_in_last(unsigned k) const noexcept;
  std::optional<std::uint32_t> runs_since_fault() const noexcept;
  // Recency-weighted probability of a real failure, with `prior` weighing as `prior_weight` runs.
  double fault_rate(double prior, double prior_weight) const noexcept {
    return (decayed_faults + prior * prior_weight) / (decayed_runs + prior_weight);
  }
  // Verdict changes per opportunity to change; 0 with fewer than two runs.
  double flip_rate() const noexcept { return runs > 1 ? static_cast<double>(flips) / (runs - 1) : 0.0; }
  // Median of the last (up to) three durations: robust to one slow or fast outlier.
  double median_recent_duration() const noexcept;
  // Smoothed, recency-weighted failure probability with a weak prior at `prior`.
  double failure_rate(double prior, double prior_weight) const noexcept;
  std::optional<double> feature(std::string_view name) const noexcept;

  std::vector<std::uint8_t> to_bytes() const;
  // Throws DecodeError on a truncated, corrupt or other-version blob.
  static TestHistory from_bytes(std::span<const std::uint8_t> bytes);

  friend bool operator==(const TestHistory&, const TestHistory&) = default;
};

}  // namespace qprio::tcp
