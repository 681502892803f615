#include "core/taxi/taxi_env.h"

#include <stdexcept>

namespace qprio::taxi {

namespace {

struct Cell {
  int row;
  int col;
};

// Landmarks R, G, Y, B in Gymnasium's index order, found on the map rather than restated.
std::array<Cell, 4> landmarks_from_map() {
  constexpr char letters[4] = {'R', 'G', 'Y', 'B'};
  std::array<Cell, 4> cells{};
  std::array<bool, 4> found{};
  for (int row = 0; row < 5; ++row)
    for (int col = 0; col < 5; ++col) {
      const char c = TaxiEnv::kMap[1 + row][2 * col + 1];
      for (int i = 0; i < 4; ++i)
        if (c == letters[i]) {
          cells[i] = Cell{row, col};
          found[i] = true;
        }
    }
  for (bool f : found)
    if (!f) throw std::logic_error("taxi map lacks a landmark");
  return cells;
}

int landmark_at(const std::array<Cell, 4>& landmarks, int row, int col) {
  for (int i = 0; i < 4; ++i)
    if (landmarks[i].row == row && landmarks[i].col == col) return i;
  return -1;
}

// The map character between a cell and its east/west neighbour decides whether the move passes.
bool can_move_east(int row, int col) { return col < 4 && TaxiEnv::kMap[1 + row][2 * col + 2] == ':'; }
bool can_move_west(int row, int col) { return col > 0 && TaxiEnv::kMap[1 + row][2 * col] == ':'; }

}  // namespace

TaxiEnv::TaxiEnv() {
  const std::array<Cell, 4> landmarks = landmarks_from_map();
  std::size_t initial = 0;
  for (std::size_t s = 0; s < kNumStates; ++s) {
    const TaxiState t = decode(s);
    if (t.passenger < 4 && t.passenger != t.destination) initial_states_[initial++] = s;
    const int here = landmark_at(landmarks, t.row, t.col);
    for (std::size_t a = 0; a < kNumActions; ++a) {
      TaxiState next = t;
      int reward = -1;
      bool terminated = false;
      switch (a) {
        case south:
          if (t.row < 4) ++next.row;
          break;
        case north:
          if (t.row > 0) --next.row;
          break;
        case east:
          if (can_move_east(t.row, t.col)) ++next.col;
          break;
        case west:
          if (can_move_west(t.row, t.col)) --next.col;
          break;
        case pickup:
          if (t.passenger < 4 && here == t.passenger)
            next.passenger = 4;
          else
            reward = -10;
          break;
        case dropoff:
          if (t.passenger == 4 && here == t.destination) {
            next.passenger = t.destination;
            reward = 20;
            terminated = true;
          } else if (t.passenger == 4 && here >= 0) {
            next.passenger = here;  // legal at the wrong landmark: the passenger waits there
          } else {
            reward = -10;
          }
          break;
      }
      table_[s * kNumActions + a] =
          Transition{static_cast<std::uint16_t>(encode(next)), static_cast<std::int8_t>(reward),
                     static_cast<std::uint8_t>(terminated ? 1 : 0)};
    }
  }
  if (initial != kNumInitialStates) throw std::logic_error("taxi map gives an unexpected initial set");
}

std::array<std::uint8_t, TaxiEnv::kNumActions> TaxiEnv::action_mask(std::size_t s) const noexcept {
  std::array<std::uint8_t, kNumActions> mask{};
  for (std::size_t a = 0; a < kNumActions; ++a) mask[a] = table_[s * kNumActions + a].next_state != s ? 1 : 0;
  return mask;
}

}  // namespace qprio::taxi
