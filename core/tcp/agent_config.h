// AgentConfig: the pairwise Q-agent's hyperparameters and training budget, with defaults and validation.
// A plain value; no shared state.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace qprio::tcp {

class ConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Legacy: how the seed agent's Bellman update stepped. Kept so stored configs still parse.
enum class StepRule : std::uint8_t {
  constant = 0,
  inverse_visits = 1,
};

// How the greedy agent's preferences become an order.
enum class RankingRule : std::uint8_t {
  comparator_sort = 0,  // merge sort with the greedy agent as the comparator
  preference_sum = 1,   // sort by summed preference against the other tests (Borda), comparator breaks ties
};

// Where the prior puts a test never seen before (docs/agent.md, "New tests", has the evidence).
enum class NewTestPlacement : std::uint8_t {
  with_never_failed = 0,  // exactly latest_failure: among the tests that never failed, by expected duration
  first = 1,              // ahead of every known test
  after_last_failed = 2,  // right after the tests whose last run failed
  last = 3,               // after every known test
};

struct AgentConfig {
  // The learner: a tabular Q-function over pair states with two actions (put a first, put b first), reward
  // = the APFDc change of the cycle (the delay one test's duration puts on the other's detection), learned
  // from every pair with a failure of every failing cycle, both actions at once (both rewards are known once
  // the verdicts are), gamma 0 (a pair is a one-step episode). Its greedy comparator departs from the prior
  // (latest_failure, or the calibrated Smith's rule once it has scored better) only where a state has
  // evidence from enough distinct failing cycles.
  std::uint32_t min_failing_cycles = 3;  // distinct failing cycles a state needs before it may override
  double evidence_z = 2.0;  // and its summed APFDc gain must be this many cycle-level standard errors from 0
  NewTestPlacement new_tests = NewTestPlacement::after_last_failed;
  // In the prior, a failure more than this many runs ago counts as none: the same 10-run window as the
  // recent-failure count. An old failure says little about the next run, and ranking it ahead of every
  // never-failed test breaks the short-first order the rare-failure histories depend on.
  std::uint32_t recency_horizon = 10;
  // Learn, over whole failing cycles, whether Smith's rule calibrated to this project orders it better than
  // latest_failure, and follow the better one as the prior (AgentModel::rule_diff_sum). Off: latest_failure always.
  bool choose_rule = true;
  RankingRule ranking = RankingRule::comparator_sort;
  std::uint32_t max_pairs = 20000;  // pairs with a failure per cycle: all while they fit, a weighted sample beyond
  std::uint32_t preference_sum_cap = 1500;  // tests compared exactly in preference_sum; sampled beyond
  std::uint64_t seed = 1;

  // Legacy fields of the seed agent (Bellman step, exploration, tie reward, table layout). The APFDc learner
  // needs none of them: it learns both actions' exact rewards without bootstrapping. They are validated,
  // stored and echoed so existing configs and the daemon's hyperparameter listing keep working.
  double alpha = 0.5;
  double gamma = 0.0;
  double epsilon = 0.1;
  double tie_reward = 0.05;
  StepRule step_rule = StepRule::inverse_visits;
  double alpha_floor = 0.0;
  bool update_both_actions = true;
  bool split_tables = true;
  std::uint32_t episodes = 1;
  std::uint32_t partners_per_failure = 32;

  // Throws ConfigError naming the first out-of-range field.
  void validate() const;
  friend bool operator==(const AgentConfig&, const AgentConfig&) = default;
};

}  // namespace qprio::tcp
