// AgentConfig: the pairwise Q-agent's settings (its evidence gate, its prior's recency window, the pairs it
// learns per cycle, its seed), with defaults and validation. A plain value; no shared state.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace qprio::tcp {

class ConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct AgentConfig {
  // The learner: a tabular Q-function over pair states with two actions (put a first, put b first), reward
  // = the APFDc change of the cycle (the delay one test's duration puts on the other's detection), learned
  // from every pair with a failure of every failing cycle, both actions at once (both rewards are known once
  // the verdicts are), as one-step episodes (gamma 0) with the sample-average step (alpha = 1/n). Its greedy
  // comparator departs from the prior (latest_failure, or the calibrated Smith's rule once it has scored
  // better) only where a state has evidence from enough distinct failing cycles.
  std::uint32_t min_failing_cycles = 3;  // distinct failing cycles a state needs before it may override
  double evidence_z = 2.0;  // and its summed APFDc gain must be this many cycle-level standard errors from 0
  // In the prior, a failure more than this many runs ago counts as none: the same 10-run window as the
  // recent-failure count. An old failure says little about the next run, and ranking it ahead of every
  // never-failed test breaks the short-first order the rare-failure histories depend on.
  std::uint32_t recency_horizon = 10;
  // Learn, over whole failing cycles, whether Smith's rule calibrated to this project orders it better than
  // latest_failure, and follow the better one as the prior (AgentModel::rule_diff_sum). Off: latest_failure always.
  bool choose_rule = true;
  std::uint32_t max_pairs = 20000;  // pairs with a failure per cycle: all while they fit, a weighted sample beyond
  std::uint64_t seed = 1;

  // Throws ConfigError naming the first out-of-range field.
  void validate() const;
  friend bool operator==(const AgentConfig&, const AgentConfig&) = default;
};

}  // namespace qprio::tcp
