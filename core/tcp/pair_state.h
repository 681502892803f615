// PairState: the discrete encoding of how two tests compare on their history (the agent's state), and its
// mirror. TestView is the per-test summary the encoding reads, computed once per cycle. Pure; thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>

#include "core/tcp/features.h"

namespace qprio::tcp {

// What the encoding and the fallback heuristic need of one test, before the cycle runs (never the cycle's
// own verdict or duration).
struct TestView {
  bool is_new = true;
  bool last_failed = false;
  std::uint8_t failures_last10 = 0;
  // Log-odds of the recency-weighted failure rate, shrunk toward the project's rate while runs are few.
  double failure_log_odds = 0.0;
  double lifetime_log_odds = 0.0;  // the same over all runs, unweighted: the long-run tendency
  double duration = 0.0;  // expected duration: median of the last three runs, or the cold-start estimate

  // `prior` is the project's failure rate, `cold_duration` the duration assumed for a new test.
  static TestView of(const TestHistory* history, double prior, double cold_duration) noexcept;
};

struct PairStates {
  std::uint32_t failure = 0;   // index into the failure table
  std::uint32_t duration = 0;  // index into the duration table
};

// Bumped whenever the state definition changes: a model trained on another encoding cannot be reused.
inline constexpr std::uint32_t kEncodingVersion = 3;
// Sizes of the two component spaces; a joint table has failure x duration states.
std::size_t failure_states() noexcept;
std::size_t duration_states() noexcept;

// The state of the ordered pair (a, b). encode(b, a) == mirror(encode(a, b)) for every a, b.
// Failure state: the new-test flags, the bucketed difference of recent failure log-odds and the sign of a
// large lifetime difference. Duration state: the flags and the bucketed log ratio of expected durations.
PairStates encode(const TestView& a, const TestView& b) noexcept;
std::uint32_t mirror_failure(std::uint32_t state) noexcept;
std::uint32_t mirror_duration(std::uint32_t state) noexcept;

}  // namespace qprio::tcp
