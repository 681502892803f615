// The exact optimal solution of Taxi-v3: fewest steps to a successful drop-off from every state.
// Pure functions of an immutable TaxiEnv; thread-safe.
#pragma once

#include <array>
#include <cstddef>

#include "core/taxi/taxi_env.h"

namespace qprio::taxi {

struct TaxiSolution {
  // Fewest steps from each state to the terminating drop-off (every state can reach it).
  std::array<int, TaxiEnv::kNumStates> steps{};
  // The largest undiscounted return from each state (equals 21 - steps on this table).
  std::array<int, TaxiEnv::kNumStates> best_return{};
  // Mean of `steps` over the 300 equally likely initial states.
  double mean_initial_steps = 0.0;
  int min_initial_steps = 0;
  int max_initial_steps = 0;
};

// Unit-cost Bellman iteration for the steps and undiscounted value iteration for the return, both
// over the environment's own transition table (model-based, no sampling).
TaxiSolution solve_taxi(const TaxiEnv& env);

}  // namespace qprio::taxi
