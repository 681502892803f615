// The generic Q-learning engine on small hand-made environments whose outcomes can be computed by hand.
#include "core/rl/q_learning.h"

#include <gtest/gtest.h>

#include <vector>

namespace qprio::rl {
namespace {

// A corridor 0 -> 1 -> 2 -> ... -> goal. Action 1 advances, action 0 stays put. The step into
// `goal` terminates with reward +10; every other step costs -1. Records the actions it was given.
struct Corridor {
  std::size_t length = 3;
  std::size_t start = 0;
  std::vector<std::size_t>* actions_seen = nullptr;

  std::size_t num_states() const { return length + 1; }
  std::size_t num_actions() const { return 2; }
  std::size_t reset(Rng&) const { return start; }
  StepResult step(std::size_t s, std::size_t a) const {
    if (actions_seen) actions_seen->push_back(a);
    if (a == 0) return {s, -1.0, false};
    if (s + 1 == length) return {length, 10.0, true};
    return {s + 1, -1.0, false};
  }
};

// The same dynamics, announcing a compile-time action count (the engine's unrolled path).
struct FixedCorridor : Corridor {
  static constexpr std::size_t kNumActions = 2;
};

static_assert(DiscreteEnvironment<Corridor>);
static_assert(DiscreteEnvironment<FixedCorridor>);

QLearningParams greedy_params(double alpha, double gamma, std::size_t max_steps = 100) {
  QLearningParams p;
  p.alpha = alpha;
  p.gamma = gamma;
  p.epsilon = 0.0;
  p.epsilon_decay = 1.0;
  p.epsilon_min = 0.0;
  p.max_steps = max_steps;
  return p;
}

TEST(QLearning, UpdateFollowsTheSeedFormula) {
  QTable q(2, 2);
  q.at(0, 1) = 2.0;
  q.at(1, 0) = 3.0;
  q.at(1, 1) = 5.0;
  q_update(q, 0, 1, StepResult{1, -1.0, false}, 0.25, 0.5);
  EXPECT_DOUBLE_EQ(q.at(0, 1), 0.75 * 2.0 + 0.25 * (-1.0 + 0.5 * 5.0));
}

TEST(QLearning, NoBootstrapPastTerminalTransition) {
  QTable q(2, 2);
  q.at(0, 1) = 2.0;
  q.at(1, 0) = 100.0;  // must be ignored: the episode ends with this transition
  q_update(q, 0, 1, StepResult{1, 10.0, true}, 0.5, 0.9);
  EXPECT_DOUBLE_EQ(q.at(0, 1), 0.5 * 2.0 + 0.5 * 10.0);
}

TEST(QLearning, EpisodeAppliesTheUpdateAlongTheTrajectory) {
  Corridor env;
  env.length = 2;
  QTable q(3, 2);
  // Prefer advancing so the greedy walk is 0 -1-> 1 -1-> 2 (terminal).
  q.at(0, 1) = 1.0;
  q.at(1, 1) = 1.0;
  q.at(2, 0) = 50.0;  // the terminal state's values must not leak into the last update
  Rng rng(1);
  const EpisodeOutcome out = run_episode(env, q, greedy_params(0.5, 0.9), 0.0, rng);
  EXPECT_TRUE(out.terminated);
  EXPECT_EQ(out.steps, 2u);
  EXPECT_DOUBLE_EQ(out.total_return, -1.0 + 10.0);
  EXPECT_DOUBLE_EQ(q.at(0, 1), 0.5 * 1.0 + 0.5 * (-1.0 + 0.9 * 1.0));
  EXPECT_DOUBLE_EQ(q.at(1, 1), 0.5 * 1.0 + 0.5 * 10.0);
}

TEST(QLearning, TruncationStillBootstraps) {
  Corridor env;
  env.length = 5;
  QTable q(6, 2);
  q.at(0, 1) = 1.0;
  q.at(1, 1) = 4.0;
  Rng rng(1);
  const EpisodeOutcome out = run_episode(env, q, greedy_params(1.0, 0.5, 1), 0.0, rng);
  EXPECT_FALSE(out.terminated);
  EXPECT_EQ(out.steps, 1u);
  EXPECT_DOUBLE_EQ(q.at(0, 1), -1.0 + 0.5 * 4.0);  // truncated, not terminal: next state still counts
}

TEST(QLearning, GreedyTiesGoToTheLowestAction) {
  std::vector<std::size_t> seen;
  Corridor env;
  env.actions_seen = &seen;
  QTable q(4, 2);  // all zero: every greedy choice is a tie
  Rng rng(1);
  const EpisodeOutcome out = run_episode(env, q, greedy_params(0.5, 0.9, 1), 0.0, rng);
  ASSERT_EQ(out.steps, 1u);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0], 0u);
  QTable tied(1, 6);
  EXPECT_EQ(tied.greedy(0), 0u);
  tied.at(0, 3) = 1.0;
  tied.at(0, 5) = 1.0;
  EXPECT_EQ(tied.greedy(0), 3u);
}

TEST(QLearning, FullExplorationPicksActionsUniformly) {
  std::vector<std::size_t> seen;
  Corridor env;
  env.length = 1000000;  // never terminates within the cap
  env.actions_seen = &seen;
  QTable q(env.num_states(), 2);
  Rng rng(5);
  run_episode(env, q, greedy_params(0.5, 0.9, 10000), 1.0, rng);
  std::size_t ones = 0;
  for (std::size_t a : seen) ones += a;
  EXPECT_EQ(seen.size(), 10000u);
  EXPECT_NEAR(static_cast<double>(ones) / 10000.0, 0.5, 0.03);
}

TEST(QLearning, EpsilonDecaysPerEpisodeDownToTheFloor) {
  Corridor env;
  QTable q(4, 2);
  QLearningParams p = greedy_params(0.5, 0.9, 5);
  p.epsilon = 1.0;
  p.epsilon_decay = 0.5;
  p.epsilon_min = 0.1;
  std::vector<double> epsilons;
  Rng rng(2);
  const TrainingTotals totals =
      train(env, q, p, 6, rng, 1, [&](const TrainingBlock& b) { epsilons.push_back(b.epsilon_sum); });
  // The first episode uses the initial epsilon; the decay applies after each episode.
  const std::vector<double> expected = {1.0, 0.5, 0.25, 0.125, 0.1, 0.1};
  ASSERT_EQ(epsilons.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_DOUBLE_EQ(epsilons[i], expected[i]) << i;
  EXPECT_DOUBLE_EQ(totals.next_epsilon, 0.1);
}

TEST(QLearning, ObserverSeesEveryBlockIncludingAShortLastOne) {
  Corridor env;
  QTable q(4, 2);
  std::vector<TrainingBlock> blocks;
  Rng rng(4);
  const TrainingTotals totals =
      train(env, q, greedy_params(0.5, 0.9, 10), 10, rng, 4, [&](const TrainingBlock& b) { blocks.push_back(b); });
  ASSERT_EQ(blocks.size(), 3u);
  EXPECT_EQ(blocks[0].first_episode, 0u);
  EXPECT_EQ(blocks[0].episodes, 4u);
  EXPECT_EQ(blocks[1].episodes_done, 8u);
  EXPECT_EQ(blocks[2].first_episode, 8u);
  EXPECT_EQ(blocks[2].episodes, 2u);
  EXPECT_EQ(blocks[2].episodes_done, 10u);
  std::size_t steps = 0;
  for (const auto& b : blocks) steps += b.steps;
  EXPECT_EQ(totals.steps, steps);
  EXPECT_EQ(totals.episodes, 10u);
}

TEST(QLearning, LearnsTheCorridor) {
  Corridor env;
  env.length = 4;
  QTable q(5, 2);
  QLearningParams p = greedy_params(0.5, 0.9, 50);
  p.epsilon = 1.0;
  p.epsilon_decay = 0.99;
  p.epsilon_min = 0.05;
  Rng rng(8);
  const TrainingTotals totals = train(env, q, p, 500, rng);
  EXPECT_EQ(totals.terminated, 500u);
  for (std::size_t s = 0; s < 4; ++s) EXPECT_EQ(q.greedy(s), 1u) << s;
}

TEST(QLearning, FixedAndDynamicActionCountsLearnIdentically) {
  Corridor dynamic_env;
  FixedCorridor fixed_env;
  dynamic_env.length = fixed_env.length = 6;
  QLearningParams p = greedy_params(0.3, 0.95, 40);
  p.epsilon = 1.0;
  p.epsilon_decay = 0.995;
  p.epsilon_min = 0.01;
  QTable a(7, 2), b(7, 2);
  Rng ra(11), rb(11);
  const TrainingTotals ta = train(dynamic_env, a, p, 300, ra);
  const TrainingTotals tb = train(fixed_env, b, p, 300, rb);
  EXPECT_EQ(ta.steps, tb.steps);
  EXPECT_EQ(a, b);
}

TEST(QLearning, SameSeedSameTableDifferentSeedDifferentTable) {
  Corridor env;
  env.length = 6;
  QLearningParams p = greedy_params(0.3, 0.95, 40);
  p.epsilon = 0.5;
  auto run = [&](std::uint64_t seed) {
    QTable q(7, 2);
    Rng rng(seed);
    train(env, q, p, 50, rng);
    return q;
  };
  EXPECT_EQ(run(3), run(3));
  EXPECT_NE(run(3), run(4));
}

}  // namespace
}  // namespace qprio::rl
