#include "core/replay/synthetic_flaky.h"

#include <algorithm>
#include <cmath>

#include "core/rl/rng.h"

namespace qprio::replay {

std::vector<std::vector<tcp::TestResult>> synthetic_flaky_history(const SyntheticFlakyParams& p) {
  rl::Rng rng(p.seed);
  struct Test {
    std::string name;
    double duration = 1.0;
    double flaky = 0.0;  // failure probability when flaky, else 0
    int broken_left = 0;
  };
  std::vector<Test> tests(static_cast<std::size_t>(std::max(p.tests, 0)));
  for (std::size_t i = 0; i < tests.size(); ++i) {
    tests[i].name = std::string("synthetic.Test").append(std::to_string(i));
    tests[i].duration = std::exp(rng.uniform() * 5.0 - 2.0);  // 0.14 s .. 20 s
    if (rng.uniform() < p.flaky_share)
      tests[i].flaky = p.flaky_failure_min + (p.flaky_failure_max - p.flaky_failure_min) * rng.uniform();
  }
  std::vector<std::size_t> stable;
  for (std::size_t i = 0; i < tests.size(); ++i)
    if (tests[i].flaky == 0.0) stable.push_back(i);

  std::vector<std::vector<tcp::TestResult>> history;
  history.reserve(static_cast<std::size_t>(std::max(p.cycles, 0)));
  for (int c = 0; c < p.cycles; ++c) {
    if (!stable.empty() && rng.uniform() < p.regression_rate) {
      const int broken = 1 + static_cast<int>(rng.below(static_cast<std::uint64_t>(std::max(p.regression_max_tests, 1))));
      const int length = 1 + static_cast<int>(rng.below(static_cast<std::uint64_t>(std::max(p.regression_max_cycles, 1))));
      for (int k = 0; k < broken; ++k) {
        Test& t = tests[stable[rng.below(stable.size())]];
        t.broken_left = std::max(t.broken_left, length);
      }
    }
    std::vector<tcp::TestResult> cycle;
    cycle.reserve(tests.size());
    for (auto& t : tests) {
      tcp::TestResult r;
      r.test = t.name;
      // Durations jitter by up to 10% around the test's own.
      r.duration = t.duration * (0.9 + 0.2 * rng.uniform());
      bool failed = false;
      if (t.flaky > 0.0) {
        failed = rng.uniform() < t.flaky;
        r.flaky = failed;  // the rerun passed
      } else if (t.broken_left > 0) {
        failed = true;
        --t.broken_left;
      } else {
        failed = rng.uniform() < p.background_failure;
      }
      r.verdict = failed ? tcp::Verdict::failed : tcp::Verdict::passed;
      cycle.push_back(std::move(r));
    }
    history.push_back(std::move(cycle));
  }
  return history;
}

}  // namespace qprio::replay
