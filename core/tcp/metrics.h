// Ranking quality metrics (APFD, APFDc, NRPA) of one ordered cycle, and their means over cycles.
// Pure functions over their arguments; thread-safe.
#pragma once

#include <cstddef>
#include <optional>
#include <span>

namespace qprio::tcp {

// One test as it was ranked: its verdict and duration in that cycle. Skipped tests are never passed in.
struct RankedOutcome {
  bool failed = false;
  double duration = 0.0;
};

struct CycleScores {
  std::optional<double> apfd;   // empty when no test failed
  std::optional<double> apfdc;  // empty when no test failed
  std::optional<double> nrpa;   // empty only for an empty cycle
};

// Outcomes in ranked order (position 0 runs first). Definitions in README.md, ties per shared/METRICS.md.
std::optional<double> apfd(std::span<const RankedOutcome> ranked);
std::optional<double> apfdc(std::span<const RankedOutcome> ranked);
std::optional<double> nrpa(std::span<const RankedOutcome> ranked);
CycleScores score(std::span<const RankedOutcome> ranked);
// Test time spent up to and including the first failing test, in seconds: how long a CI user waits
// for the first red test. Empty when no test failed.
std::optional<double> first_failure_seconds(std::span<const RankedOutcome> ranked);
// The same as a share of the cycle's test time (in (0, 1]); of its tests by count when the cycle took no
// time. What decides whether a subset of a share of the time catches the cycle. Empty when no test failed.
std::optional<double> first_failure_share(std::span<const RankedOutcome> ranked);

// Running means with the conventions of README.md: APFD/APFDc over cycles with failures,
// NRPA over all cycles, nrpa6 over cycles with at least 6 ranked tests.
class MetricMeans {
 public:
  void add(const CycleScores& s, std::size_t ranked_tests);
  std::optional<double> apfd() const;
  std::optional<double> apfdc() const;
  std::optional<double> nrpa() const;
  std::optional<double> nrpa6() const;
  std::size_t cycles() const noexcept { return cycles_; }

 private:
  std::size_t cycles_ = 0;
  double apfd_sum_ = 0, apfdc_sum_ = 0, nrpa_sum_ = 0, nrpa6_sum_ = 0;
  std::size_t apfd_n_ = 0, apfdc_n_ = 0, nrpa_n_ = 0, nrpa6_n_ = 0;
};

}  // namespace qprio::tcp
