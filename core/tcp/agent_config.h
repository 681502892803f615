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

// How far one Bellman update moves a value toward its target.
enum class StepRule : std::uint8_t {
  constant = 0,        // alpha every time
  inverse_visits = 1,  // max(1/visits of (state, action), alpha_floor): a running mean of the targets
};

// How the greedy agent's preferences become an order.
enum class RankingRule : std::uint8_t {
  comparator_sort = 0,  // merge sort with the greedy agent as the comparator
  preference_sum = 1,   // sort by summed preference against the other tests (Borda), comparator breaks ties
};

struct AgentConfig {
  // Defaults differ from the seed's (alpha 0.5, gamma 0.9, constant step, tie reward 0.5) on replay
  // evidence recorded in README.md ("Agent defaults").
  double alpha = 0.5;    // step size of the constant rule
  double gamma = 0.0;    // discount of the next pair's value (the next pair is unrelated: no bootstrap)
  double epsilon = 0.1;  // exploration during training (with both actions updated it only orders the updates)
  double tie_reward = 0.05;  // reward for putting the shorter of two equal-verdict tests first
  StepRule step_rule = StepRule::inverse_visits;
  double alpha_floor = 0.0;  // lower bound of the inverse_visits step (0: plain running mean)
  bool update_both_actions = true;  // both rewards are known once verdicts are: learn from both
  bool split_tables = true;  // separate failure and duration tables instead of one joint table
  RankingRule ranking = RankingRule::comparator_sort;
  // Visits a state needs before its learned values are trusted over the history heuristic.
  std::uint32_t min_visits = 1;
  std::uint32_t episodes = 1;          // passes over the cycle's pairs per learn()
  std::uint32_t max_pairs = 20000;     // all pairs while n(n-1)/2 fits, a seeded sample beyond
  std::uint32_t partners_per_failure = 32;  // passing partners drawn for each failing test when sampling
  std::uint32_t preference_sum_cap = 1500;  // tests compared exactly in preference_sum; sampled beyond
  std::uint64_t seed = 1;

  // Throws ConfigError naming the first out-of-range field.
  void validate() const;
  friend bool operator==(const AgentConfig&, const AgentConfig&) = default;
};

}  // namespace qprio::tcp
