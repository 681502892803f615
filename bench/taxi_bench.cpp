// Training throughput of the Q-learning engine on Taxi-v3, in environment steps per second
// (items_per_second), single-threaded.
#include <benchmark/benchmark.h>

#include <cstdint>

#include "core/rl/q_learning.h"
#include "core/taxi/taxi_benchmark.h"
#include "core/taxi/taxi_env.h"

namespace {

using qprio::rl::QTable;
using qprio::rl::Rng;
using qprio::taxi::TaxiEnv;

// The default benchmark run: 10,000 episodes from a fresh table, epsilon 1.0 decaying to 0.01.
void BM_TaxiTrainDefaults(benchmark::State& state) {
  const TaxiEnv env;
  const qprio::rl::QLearningParams params;  // the seed's defaults
  std::uint64_t steps = 0, seed = 1;
  for (auto _ : state) {
    QTable q(env.num_states(), env.num_actions());
    Rng rng(seed++);
    TaxiEnv local = env;
    const auto totals = qprio::rl::train(local, q, params, 10000, rng);
    steps += totals.steps;
    benchmark::DoNotOptimize(q.values().data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(steps));
  state.counters["steps_per_run"] = static_cast<double>(steps) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_TaxiTrainDefaults)->Unit(benchmark::kMillisecond);

// Steady state after convergence: mostly greedy short episodes (epsilon at its 0.01 floor), the
// regime a long run spends most of its time in.
void BM_TaxiTrainConverged(benchmark::State& state) {
  TaxiEnv env;
  qprio::rl::QLearningParams params;
  QTable q(env.num_states(), env.num_actions());
  Rng rng(7);
  qprio::rl::train(env, q, params, 10000, rng);
  params.epsilon = params.epsilon_min;
  std::uint64_t steps = 0;
  for (auto _ : state) {
    const auto totals = qprio::rl::train(env, q, params, 10000, rng);
    steps += totals.steps;
    benchmark::DoNotOptimize(q.values().data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(steps));
}
BENCHMARK(BM_TaxiTrainConverged)->Unit(benchmark::kMillisecond);

// Pure exploration (epsilon 1, no decay): random-walk episodes that run to max_steps.
void BM_TaxiTrainExploring(benchmark::State& state) {
  TaxiEnv env;
  qprio::rl::QLearningParams params;
  params.epsilon_decay = 1.0;
  QTable q(env.num_states(), env.num_actions());
  Rng rng(9);
  std::uint64_t steps = 0;
  for (auto _ : state) {
    const auto totals = qprio::rl::train(env, q, params, 1000, rng);
    steps += totals.steps;
    benchmark::DoNotOptimize(q.values().data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(steps));
}
BENCHMARK(BM_TaxiTrainExploring)->Unit(benchmark::kMillisecond);

// The whole core function the CLI and the daemon call: training, both evaluations and the curve.
void BM_TaxiBenchmarkRun(benchmark::State& state) {
  qprio::taxi::TaxiParams params;
  std::uint64_t steps = 0;
  for (auto _ : state) {
    const auto report = qprio::taxi::run_taxi_benchmark(params);
    steps += report.train_steps;
    ++params.seed;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(steps));
}
BENCHMARK(BM_TaxiBenchmarkRun)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
