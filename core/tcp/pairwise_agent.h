// The pairwise Q-agent over a Model: training on one finished cycle's pairs (the environment's episodes)
// and the greedy preference and ranking it yields. Training mutates the model (one writer); preference and
// ranking only read it and may run concurrently.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "core/tcp/model.h"
#include "core/tcp/pair_state.h"

namespace qprio::tcp {

// A test's outcome in the cycle being learned: the labels, used by training only.
struct Outcome {
  bool failed = false;
  double duration = 0.0;
};

// Reward of putting `first` before `second` (section 3 of the issue), split into its failure part and its
// equal-verdict duration part so split tables can learn each over its own state.
struct Reward {
  double failure = 0.0;
  double duration = 0.0;
  double total() const noexcept { return failure + duration; }
};
Reward reward(const Outcome& first, const Outcome& second, double tie_reward) noexcept;

// Learned preference for a before b (Q(s, put a first) - Q(s, put b first)), summed over the tables whose
// state has at least config.min_visits visits; empty when none has. Antisymmetric: preference(b, a) ==
// -preference(a, b).
std::optional<double> preference(const Model& model, const TestView& a, const TestView& b) noexcept;

// History heuristic for unvisited or indifferent states: last failure first, then more failures among the
// last 10 runs, then shorter first. Strict: false for equals, so index order decides.
bool heuristic_before(const TestView& a, const TestView& b) noexcept;

// The greedy agent as comparator: learned preference when it has one, else the heuristic.
bool agent_before(const Model& model, const TestView& a, const TestView& b) noexcept;

// Episodes over the cycle's (sampled) pairs with epsilon-greedy actions and Bellman updates, mirrored.
// `cycle_index` seeds the sampling and exploration, so the same history always trains the same model.
std::size_t train_on_cycle(Model& model, std::span<const TestView> views, std::span<const Outcome> outcomes,
                           std::uint64_t cycle_index);

// The order (indices into views) in which to run the tests under the model's ranking rule.
std::vector<std::size_t> rank_views(const Model& model, std::span<const TestView> views);

}  // namespace qprio::tcp
