// Tabular Q-learning over any discrete environment: epsilon-greedy episodes, each step learned by q_update
// (q_update.h) with a constant alpha. Stateless free functions; a call touches only its arguments (one
// QTable/Rng per thread).
#pragma once

#include <concepts>
#include <cstddef>
#include <cstdint>

#include "core/rl/q_table.h"
#include "core/rl/q_update.h"
#include "core/rl/rng.h"

namespace qprio::rl {

// A discrete environment. reset() draws the first state of an episode; step() is then called in
// episode order, so an environment may keep its own episode cursor (step need not be a pure
// function of (state, action)). States are 0..num_states()-1, actions 0..num_actions()-1.
// An environment whose action count is a compile-time constant may say so with
// `static constexpr std::size_t kNumActions`; the engine then unrolls its inner loops.
template <class Env>
concept DiscreteEnvironment = requires(Env& env, Rng& rng, std::size_t state, std::size_t action) {
  { env.num_states() } -> std::convertible_to<std::size_t>;
  { env.num_actions() } -> std::convertible_to<std::size_t>;
  { env.reset(rng) } -> std::convertible_to<std::size_t>;
  { env.step(state, action) } -> std::same_as<StepResult>;
};

struct QLearningParams {
  double alpha = 0.9;            // learning rate, (0, 1]
  double gamma = 0.95;           // discount, [0, 1]
  double epsilon = 1.0;          // exploration probability of the first episode, [0, 1]
  double epsilon_decay = 0.9995; // multiplied into epsilon after every episode, (0, 1]
  double epsilon_min = 0.01;     // floor applied after each decay, [0, 1]
  std::size_t max_steps = 100;   // an episode is truncated (not terminated) after this many steps
};

namespace detail {

template <std::size_t N>
inline std::size_t argmax_fixed(const double* row) noexcept {
  std::size_t best = 0;
  double best_value = row[0];
  for (std::size_t a = 1; a < N; ++a) {
    const bool better = row[a] > best_value;  // strict: ties keep the lowest index (numpy's argmax)
    best = better ? a : best;
    best_value = better ? row[a] : best_value;
  }
  return best;
}

template <std::size_t N>
inline double max_fixed(const double* row) noexcept {
  double m = row[0];
  for (std::size_t a = 1; a < N; ++a) m = row[a] > m ? row[a] : m;
  return m;
}

inline std::size_t argmax_dynamic(const double* row, std::size_t n) noexcept {
  std::size_t best = 0;
  for (std::size_t a = 1; a < n; ++a)
    if (row[a] > row[best]) best = a;
  return best;
}

inline double max_dynamic(const double* row, std::size_t n) noexcept {
  double m = row[0];
  for (std::size_t a = 1; a < n; ++a) m = row[a] > m ? row[a] : m;
  return m;
}

template <class Env>
constexpr std::size_t static_actions() {
  if constexpr (requires { Env::kNumActions; })
    return Env::kNumActions;
  else
    return 0;
}

}  // namespace detail

// One step learned into a flat table: Q(s,a) <- (1-alpha)·Q(s,a) + alpha·(r + gamma·max_a' Q(s',a')), where
// the bracket is r alone after a terminal transition (no bootstrap past the end).
inline void q_update(QTable& q, std::size_t s, std::size_t a, const StepResult& step, double alpha,
                     double gamma) noexcept {
  const double next_max = step.terminated ? 0.0 : q.max_value(step.next_state);
  q_update(q.at(s, a), step, gamma, next_max, ConstantStep{alpha});
}

struct EpisodeOutcome {
  double total_return = 0.0;
  std::size_t steps = 0;
  bool terminated = false;  // false: truncated at max_steps
};

// One learning episode from env.reset(rng). Allocation-free. The Q-table must be sized
// env.num_states() x env.num_actions().
template <DiscreteEnvironment Env>
EpisodeOutcome run_episode(Env& env, QTable& q, const QLearningParams& p, double epsilon, Rng& rng) {
  constexpr std::size_t kFixed = detail::static_actions<Env>();
  const std::size_t actions = kFixed != 0 ? kFixed : q.actions();
  double* const table = q.values().data();
  const ConstantStep step_size{p.alpha};
  const double gamma = p.gamma;

  EpisodeOutcome out;
  std::size_t s = env.reset(rng);
  while (out.steps < p.max_steps) {
    double* const row = table + s * actions;
    std::size_t a;
    if (rng.uniform() < epsilon) {
      a = static_cast<std::size_t>(rng.below(actions));
    } else if constexpr (kFixed != 0) {
      a = detail::argmax_fixed<kFixed>(row);
    } else {
      a = detail::argmax_dynamic(row, actions);
    }
    const StepResult step = env.step(s, a);
    ++out.steps;
    out.total_return += step.reward;
    double next_max = 0.0;  // not read after a terminal step
    if (!step.terminated) {
      const double* next_row = table + step.next_state * actions;
      if constexpr (kFixed != 0)
        next_max = detail::max_fixed<kFixed>(next_row);
      else
        next_max = detail::max_dynamic(next_row, actions);
    }
    q_update(row[a], step, gamma, next_max, step_size);
    if (step.terminated) {
      out.terminated = true;
      break;
    }
    s = step.next_state;
  }
  return out;
}

// Statistics of one block of consecutive training episodes, handed to the observer.
struct TrainingBlock {
  std::size_t first_episode = 0;  // 0-based index of the block's first episode
  std::size_t episodes = 0;       // episodes in this block (the last block may be shorter)
  std::size_t episodes_done = 0;  // episodes finished so far, this block included
  std::size_t steps = 0;
  std::size_t terminated = 0;     // episodes of the block that reached a terminal transition
  double total_return = 0.0;
  double epsilon_sum = 0.0;       // sum of the epsilons the block's episodes used
};

struct TrainingTotals {
  std::size_t episodes = 0;
  std::size_t steps = 0;
  std::size_t terminated = 0;
  double next_epsilon = 0.0;  // the epsilon the next episode would use
};

struct NoTrainingObserver {
  void operator()(const TrainingBlock&) const noexcept {}
};

// Trains for `episodes` episodes. Epsilon starts at p.epsilon and after every episode becomes
// max(epsilon_min, epsilon·epsilon_decay). `observer(const TrainingBlock&)` runs once per
// `block_size` episodes (and after a shorter final block), never inside an episode, so a
// learning curve or a progress bar costs nothing per step. block_size 0 means one block.
template <DiscreteEnvironment Env, class Observer = NoTrainingObserver>
TrainingTotals train(Env& env, QTable& q, const QLearningParams& p, std::size_t episodes, Rng& rng,
                     std::size_t block_size = 0, Observer&& observer = {}) {
  if (block_size == 0) block_size = episodes == 0 ? 1 : episodes;
  TrainingTotals totals;
  double epsilon = p.epsilon;
  TrainingBlock block;
  for (std::size_t episode = 0; episode < episodes; ++episode) {
    const EpisodeOutcome outcome = run_episode(env, q, p, epsilon, rng);
    block.steps += outcome.steps;
    block.terminated += outcome.terminated ? 1 : 0;
    block.total_return += outcome.total_return;
    block.epsilon_sum += epsilon;
    ++block.episodes;
    epsilon *= p.epsilon_decay;
    if (epsilon < p.epsilon_min) epsilon = p.epsilon_min;
    if (block.episodes == block_size || episode + 1 == episodes) {
      block.episodes_done = episode + 1;
      totals.steps += block.steps;
      totals.terminated += block.terminated;
      observer(static_cast<const TrainingBlock&>(block));
      block = TrainingBlock{};
      block.first_episode = episode + 1;
    }
  }
  totals.episodes = episodes;
  totals.next_epsilon = epsilon;
  return totals;
}

}  // namespace qprio::rl
