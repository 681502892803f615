// History rules: the one-line orders that read only a test's history and expected duration (the
// `latest_failure` order, Smith's rule, last verdict failed then recent failures, shortest_first). One
// definition shared by the agent's prior, the replay baselines and the daemon's shadow baseline, so they
// can never drift apart.
// Pure functions; thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/tcp/test_history.h"

namespace qprio::tcp {

class Prioritizer;

// Which failures a rule counts. The published rules, and so the baselines and the shadow baseline, count
// every recorded failure; the agent counts only real ones (TestHistory's fault fields: a flaky failure,
// contradicted by a rerun of the same code, counts as a pass), so a mostly-flaky test sinks.
enum class FailureEvidence : std::uint8_t { every_failure, real_failures };

// What the rules read of one test before the cycle runs.
struct RuleKey {
  // Runs since the last failure (1 = the last run failed); kNeverFailed for a test that never failed or
  // was never seen, so it sorts after every test that ever failed.
  static constexpr std::uint32_t kNeverFailed = 0xffffffffu;
  std::uint32_t runs_since_failure = kNeverFailed;
  double expected_duration = 0.0;  // Prioritizer::expected_duration: the one duration key everywhere
  std::string_view name;

  static RuleKey of(const TestHistory* history, double expected_duration, std::string_view name,
                    FailureEvidence evidence = FailureEvidence::every_failure) noexcept;
  friend bool operator==(const RuleKey&, const RuleKey&) = default;  // names by content
};

// latest_failure: the test whose latest failure is most recent first (runs since its last failure,
// ascending; never failed last), then shorter expected duration first, then name (byte order).
// A strict weak order; false for a test and itself.
bool latest_failure_before(const RuleKey& a, const RuleKey& b) noexcept;

// Smith's rule. Failure probability p = (decayed failures + 0.5) / (decayed runs + 1) with the histories'
// decay (TestHistory::kFailureDecay, 0.8 per run); a test never seen gets p = 0.5. Score p / (d + eps):
// expected failures per second of test time, the exchange argument for expected time to first failure.
inline constexpr double kSmithEpsFraction = 0.01;  // eps = 1% of the median expected duration of known tests
double smith_probability(const TestHistory* history,
                         FailureEvidence evidence = FailureEvidence::every_failure) noexcept;
double smith_score(double probability, double expected_duration, double eps) noexcept;
// eps from the median expected duration of the known tests; a tiny floor keeps the score finite when
// every known test reports 0 s (many Commons classes do).
double smith_eps(double median_expected_duration) noexcept;

// Orders of a cycle's tests (indices into `tests`) from the Prioritizer's histories as they stand.
std::vector<std::size_t> latest_failure_order(std::span<const std::string> tests, const Prioritizer& p);
// The same from the tests' histories as p.histories_of(tests) returned them.
std::vector<std::size_t> latest_failure_order(std::span<const std::string> tests,
                                              std::span<const TestHistory* const> histories, const Prioritizer& p);
std::vector<std::size_t> latest_failure_order(std::span<const std::string_view> tests,
                                              std::span<const TestHistory* const> histories, const Prioritizer& p);
// Higher Smith score first, ties by name.
std::vector<std::size_t> smith_rule_order(std::span<const std::string> tests, const Prioritizer& p);

// The history-only rules read the Prioritizer's histories as they stand before the cycle is learned.
// A test without history counts as one that never failed and whose duration is 0: it comes after
// every test that failed in its last 10 runs, and otherwise ahead of every known test that took time
// (new tests are run early, the usual CI habit, and no duration is invented for them). Remaining ties
// break by test name (byte order), so the score never depends on the file's row order.

// The replay's `last_failure_first` baseline: the tests whose last verdict failed first, then more failures
// in the last 10 runs, then shorter expected duration. Unlike latest_failure it does not rank by how many
// runs ago a test last failed: past the last run, only the count of recent failures orders tests.
std::vector<std::size_t> last_failed_then_recent_failures_order(std::span<const std::string> tests,
                                                               const Prioritizer& p);

// Shorter expected duration first.
std::vector<std::size_t> shortest_first_order(std::span<const std::string> tests, const Prioritizer& p);

}  // namespace qprio::tcp
