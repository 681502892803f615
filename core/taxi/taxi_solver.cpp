#include "core/taxi/taxi_solver.h"

#include <algorithm>
#include <climits>
#include <stdexcept>

namespace qprio::taxi {

namespace {

constexpr int kUnreached = INT_MAX / 2;
constexpr int kNoReturn = INT_MIN / 2;

}  // namespace

TaxiSolution solve_taxi(const TaxiEnv& env) {
  TaxiSolution out;
  out.steps.fill(kUnreached);
  out.best_return.fill(kNoReturn);
  // Both iterations are monotone and converge in at most kNumStates sweeps; with gamma = 1 and
  // negative step rewards no cycle can improve the return, so value iteration terminates too.
  for (std::size_t sweep = 0; sweep <= TaxiEnv::kNumStates; ++sweep) {
    bool changed = false;
    for (std::size_t s = 0; s < TaxiEnv::kNumStates; ++s) {
      for (std::size_t a = 0; a < TaxiEnv::kNumActions; ++a) {
        const rl::StepResult r = env.step(s, a);
        const int reward = static_cast<int>(r.reward);
        int steps = kUnreached;
        int ret = kNoReturn;
        if (r.terminated) {
          steps = 1;
          ret = reward;
        } else {
          if (out.steps[r.next_state] != kUnreached) steps = 1 + out.steps[r.next_state];
          if (out.best_return[r.next_state] != kNoReturn) ret = reward + out.best_return[r.next_state];
        }
        if (steps < out.steps[s]) {
          out.steps[s] = steps;
          changed = true;
        }
        if (ret > out.best_return[s]) {
          out.best_return[s] = ret;
          changed = true;
        }
      }
    }
    if (!changed) break;
  }
  long total = 0;
  out.min_initial_steps = kUnreached;
  out.max_initial_steps = 0;
  for (std::size_t s : env.initial_states()) {
    const int steps = out.steps[s];
    if (steps == kUnreached) throw std::logic_error("taxi start state cannot reach the goal");
    total += steps;
    out.min_initial_steps = std::min(out.min_initial_steps, steps);
    out.max_initial_steps = std::max(out.max_initial_steps, steps);
  }
  out.mean_initial_steps = static_cast<double>(total) / static_cast<double>(env.initial_states().size());
  return out;
}

}  // namespace qprio::taxi
