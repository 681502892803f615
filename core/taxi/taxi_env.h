// TaxiEnv: Gymnasium's Taxi-v3 (default arguments), dynamics derived from the map into a flat transition table.
// Immutable after construction: safe to share across threads.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/rl/q_learning.h"
#include "core/rl/rng.h"

namespace qprio::taxi {

struct TaxiState {
  int row = 0;          // 0..4, 0 = top
  int col = 0;          // 0..4, 0 = left
  int passenger = 0;    // 0..3 a landmark (R, G, Y, B), 4 = in the taxi
  int destination = 0;  // 0..3 a landmark
};

enum TaxiAction : std::uint8_t { south = 0, north = 1, east = 2, west = 3, pickup = 4, dropoff = 5 };

class TaxiEnv {
 public:
  static constexpr std::size_t kNumStates = 500;
  static constexpr std::size_t kNumActions = 6;
  static constexpr std::size_t kNumInitialStates = 300;

  // The map exactly as Gymnasium draws it; '|' blocks east/west moves, ':' does not.
  static constexpr std::array<const char*, 7> kMap = {
      "+---------+", "|R: | : :G|", "| : | : : |", "| : : : : |",
      "| | : | : |", "|Y| : |B: |", "+---------+"};

  TaxiEnv();

  static constexpr std::size_t encode(const TaxiState& t) noexcept {
    return static_cast<std::size_t>(((t.row * 5 + t.col) * 5 + t.passenger) * 4 + t.destination);
  }
  static constexpr TaxiState decode(std::size_t s) noexcept {
    const int v = static_cast<int>(s);
    return TaxiState{v / 100, (v / 20) % 5, (v / 4) % 5, v % 4};
  }

  std::size_t num_states() const noexcept { return kNumStates; }
  std::size_t num_actions() const noexcept { return kNumActions; }

  // A uniformly drawn initial state: passenger waiting at a landmark that is not the destination.
  std::size_t reset(rl::Rng& rng) const noexcept {
    return initial_states_[static_cast<std::size_t>(rng.below(kNumInitialStates))];
  }

  rl::StepResult step(std::size_t s, std::size_t a) const noexcept {
    const Transition& t = table_[s * kNumActions + a];
    return rl::StepResult{t.next_state, static_cast<double>(t.reward), t.terminated != 0};
  }

  // Gymnasium's info["action_mask"]: flag a is 1 exactly when action a changes the state.
  std::array<std::uint8_t, kNumActions> action_mask(std::size_t s) const noexcept;

  // The 300 initial states in increasing order.
  std::span<const std::size_t> initial_states() const noexcept { return initial_states_; }

 private:
  struct Transition {
    std::uint16_t next_state;
    std::int8_t reward;
    std::uint8_t terminated;
  };
  std::array<Transition, kNumStates * kNumActions> table_{};
  std::array<std::size_t, kNumInitialStates> initial_states_{};
};

static_assert(rl::DiscreteEnvironment<TaxiEnv>);

}  // namespace qprio::taxi
