// The one Q-learning update of the project: Q(s,a) <- Q(s,a) + alpha·(target − Q(s,a)), the target being the
// step's reward plus, unless the step ended the episode, gamma times the best value of the next state. Two
// step-size rules: a constant alpha (the Taxi benchmark) and the sample average, alpha = 1/n on the n-th
// visit of (s, a) (the pairwise agent). Both learners run q_update; only the rule differs.
// Pure functions of their arguments; thread-safe on distinct values.
#pragma once

#include <cstddef>

namespace qprio::rl {

// What one environment step returns.
struct StepResult {
  std::size_t next_state = 0;
  double reward = 0.0;
  bool terminated = false;  // a true terminal transition: its target is the reward alone
};

// r, or r + gamma·max_a' Q(s',a') after a step that did not end the episode. `next_max` is read only then,
// so a caller may pass anything (0) for a terminal step and skip looking the next state up.
inline double q_target(const StepResult& step, double gamma, double next_max) noexcept {
  return step.terminated ? step.reward : step.reward + gamma * next_max;
}

// A fixed alpha in (0, 1], applied as (1 − alpha)·Q + alpha·target: the form the Taxi figures are pinned in
// (tests/core/taxi_*), which rounds differently from Q + alpha·(target − Q).
struct ConstantStep {
  double alpha = 0.9;
  using Value = double;  // Q(s,a) itself
  void operator()(Value& q, double target) const noexcept { q = (1.0 - alpha) * q + alpha * target; }
};

// alpha = 1/n on the n-th visit of (s, a): Q(s,a) is the mean of the n targets seen. Kept as the sum of the
// targets, n·Q, since Q_n = Q_{n−1} + (target − Q_{n−1})/n is n·Q_n = (n−1)·Q_{n−1} + target: one addition
// per visit and no division, so what a learner compares across actions visited equally often (the sign of
// Q(s,1) − Q(s,0), a t-statistic over visits) is read off the sums, not off means rounded at every step.
// The learner counts n beside the sum (Q = sum / n): one count per state when every visit updates every
// action, as a learner that observes all actions' rewards does (PagedQTable).
struct SampleAverageStep {
  using Value = double;  // n·Q(s,a)
  void operator()(Value& sum, double target) const noexcept { sum += target; }
};

// One Q-learning update of the value `q` of (s, a) after `step`, under the step rule `rule`.
template <class Step>
inline void q_update(typename Step::Value& q, const StepResult& step, double gamma, double next_max,
                     const Step& rule) noexcept {
  rule(q, q_target(step, gamma, next_max));
}

}  // namespace qprio::rl
