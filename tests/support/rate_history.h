// A seeded history on which the two history rules' comparisons disagree: eight tests of 0.5 s to 64 s,
// each failing at its own seeded rate, over twelve cycles. With seed 40 the calibrated Smith's rule scores
// the higher APFDc while latest_failure reaches first failures sooner, so an order a subset is cut from
// differs from the whole order (tcp::RankObjective). Shared by the core, service and daemon tests of that
// rule, which each assert the disagreement before relying on it. Pure; thread-safe.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/rl/rng.h"
#include "core/tcp/result.h"

namespace qprio::testing {

struct RateHistory {
  std::vector<std::string> names;                  // t0..t7
  std::vector<std::vector<tcp::TestResult>> cycles;  // each with every test once
};

inline RateHistory rate_history(std::uint64_t seed = 40) {
  const double durations[8] = {0.5, 1, 2, 4, 8, 16, 32, 64};
  rl::Rng rng(seed);
  double rate[8];
  for (double& r : rate) r = 0.05 + 0.4 * rng.uniform();
  RateHistory h;
  for (int k = 0; k < 8; ++k) h.names.push_back(std::string("t").append(std::to_string(k)));
  for (int cycle = 0; cycle < 12; ++cycle) {
    std::vector<tcp::TestResult>& results = h.cycles.emplace_back();
    for (int k = 0; k < 8; ++k) {
      tcp::TestResult r;
      r.test = h.names[k];
      r.verdict = rng.uniform() < rate[k] ? tcp::Verdict::failed : tcp::Verdict::passed;
      r.duration = durations[k];
      results.push_back(r);
    }
  }
  return h;
}

}  // namespace qprio::testing
