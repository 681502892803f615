// A seeded synthetic CI history with flaky tests, for measuring whether a ranker lets flaky failures
// outrank real ones (tests/core/tcp_flaky_ranking_test.cpp). Real faults come as regressions: a few
// non-flaky tests break together and stay broken for a few cycles until fixed. Flaky tests fail at
// random, independently of any change, and their runner reruns the failure, so the result comes
// marked flaky (failed, then passed): the mark is exactly what tells the two kinds apart.
// Pure function of its parameters; thread-safe.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/tcp/result.h"

namespace qprio::replay {

struct SyntheticFlakyParams {
  std::uint64_t seed = 1;
  int tests = 200;
  int cycles = 300;
  double flaky_share = 0.15;          // of the tests
  double flaky_failure_min = 0.15;    // each flaky test fails with a probability drawn from [min, max]
  double flaky_failure_max = 0.45;
  double regression_rate = 0.35;      // probability that a cycle introduces a regression
  int regression_max_tests = 3;       // tests broken by one regression (1..max)
  int regression_max_cycles = 5;      // cycles until it is fixed (1..max)
  double background_failure = 0.003;  // a real one-off failure of any non-flaky test
};

// cycles x tests results (every test runs in every cycle), in a fixed test order per cycle.
// Failed and flaky = a flaky failure; failed and not flaky = a real failure.
std::vector<std::vector<tcp::TestResult>> synthetic_flaky_history(const SyntheticFlakyParams& params);

}  // namespace qprio::replay
