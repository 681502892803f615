// PairState: the discrete encoding of how two tests compare on what predicts the next failure (the agent's
// state), and its mirror. TestView is the per-test summary the encoding and the prior read, computed once
// per cycle from earlier cycles only. Pure; thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/tcp/test_history.h"
#include "core/tcp/history_rules.h"

namespace qprio::tcp {

// The project's own failure rates, which a test's calibrated failure probability is smoothed toward:
// of all runs, and of first runs (a new test's). Laplace-smoothed counts from AgentModel (failure_counts).
struct FailurePrior {
  double known = 0.5;
  double first_run = 0.5;
};

// What the encoding and the prior need of one test, before the cycle runs (never the cycle's own verdict
// or duration).
struct TestView {
  bool is_new = true;
  bool flaky = false;  // verdict flips often, or its retries disagreed within a cycle
  std::uint8_t failures_last10 = 0;
  RuleKey rule;       // runs since the last failure, expected duration, name: the latest_failure key
  double smith = 0.0;  // Smith's-rule score p / (d + eps)
  double smith_p = 0.5;  // its p
  // Calibrated Smith score: p = (decayed failures + project rate) / (decayed runs + 1), the project's
  // first-run failure rate for a new test, over (d + eps). The fixed 0.5 of smith_rule keeps a test that
  // never failed at p >= 0.083 forever (decayed runs cap at 5); the project's rate is the better default.
  double calibrated = 0.0;
  double eps = 0.0;    // the eps of that score, also the floor of the duration ratio
  // Logs precomputed once per test, so encoding a pair (once per comparison while ranking) takes none.
  double log_duration = 0.0;  // log(expected duration + eps)
  double log_smith = 0.0;     // log(smith)
  // What this cycle's change says of the test (change_signals.h, change_level); 0 without a change.
  std::uint8_t change_level = 0;
  // Smith's score with the change-calibrated probability of the test's cell (agent_prior.h); 0 without a change.
  double change_score = 0.0;
  // The change's continuous evidence (change_signals.h: co_failure + names): the change prior's tie-break.
  double change_evidence = 0.0;

  // `expected_duration` is Prioritizer::expected_duration of the test; `eps` from smith_eps().
  // Views built by hand (tests) call finish() after setting the fields the logs derive from.
  void finish() noexcept;
  static TestView of(const TestHistory* history, double expected_duration, double eps, std::string_view name,
                     const FailurePrior& prior = {}) noexcept;
  // Every field equal (names by content): what tells a cache of orders (prior_orders.h) it has these views.
  friend bool operator==(const TestView&, const TestView&) = default;
};

// Bumped whenever the state definition changes: a model trained on another encoding cannot be reused.
inline constexpr std::uint32_t kEncodingVersion = 4;
// Number of pair states: the history states (as before changes were read) times the change buckets.
// A history state keeps its index in change bucket 0, so tables learned before changes existed still fit.
std::size_t pair_states() noexcept;
std::size_t history_pair_states() noexcept;

// How a's change level compares with b's (change_signals.h): 0 equal; +-3 only one's own file changed;
// +-2 else their co-failure levels differ; +-1 else their name levels differ (positive: a's is stronger).
int change_bucket(std::uint8_t level_a, std::uint8_t level_b) noexcept;
inline constexpr int kChangeBucketRadius = 3;

// The state of the ordered pair (a, b): each test's failure-recency bucket and recent-failure-count bucket
// (with its flakiness flag), the bucketed log ratio of expected durations, the sign of a clear Smith's-
// rule preference and the change bucket of their change levels. encode(b, a) == mirror(encode(a, b)) for every a, b.
std::uint32_t encode(const TestView& a, const TestView& b) noexcept;
// The same encoding from its parts: category(a), category(b), a.log_duration - b.log_duration and
// a.log_smith - b.log_smith (what a ranking that precomputes each test's parts once compares).
std::uint32_t encode(std::uint32_t category_a, std::uint32_t category_b, double log_duration_diff,
                     double log_smith_diff, int change_bucket = 0) noexcept;
std::uint32_t mirror(std::uint32_t state) noexcept;
// The ordered category pair of a state: category_a * categories() + category_b (any change bucket).
std::uint32_t category_pair(std::uint32_t state) noexcept;

// A test's failure-recency bucket, 0..7: new; runs since its last failure 1, 2, 3-4, 5-9, 10-29, >= 30;
// known and never failed. The change prior's cells count by it too (agent_prior.h).
std::uint32_t recency_bucket(const TestView& v) noexcept;
inline constexpr std::uint32_t kRecencyBuckets = 8;

// One test's category (exposed for tests and docs): recency bucket x count bucket x flaky flag.
std::uint32_t category(const TestView& v) noexcept;
std::size_t categories() noexcept;

}  // namespace qprio::tcp
