// AgentComparator: the greedy agent's comparator (agent_before) over flat per-test keys. What the
// comparison reads of each test (its category, logs, prior position, calibrated score, name) is taken
// from the views once, and each pair state's learned preference is looked up at most once per ranking
// instead of once per comparison. Every answer equals agent_before's, so the merge sort's order is the
// same (tests/core/tcp_agent_ranking_test.cpp compares both on seeded random views with ties).
// Thread-safety: one comparator per ranking (it fills its table of decisions as it goes); the model and
// the views it was built from must outlive it and must not change meanwhile.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "core/tcp/agent_model.h"
#include "core/tcp/agent_prior.h"
#include "core/tcp/name_heads.h"
#include "core/tcp/pair_state.h"
#include "core/tcp/prior_orders.h"

namespace qprio::tcp {

class AgentComparator {
 public:
  AgentComparator(const AgentModel& model, std::span<const TestView> views, bool with_change = false,
                  RankObjective objective = RankObjective::all_failures);

  // agent_before(model, views[a], views[b], with_change, objective).
  bool operator()(std::size_t a, std::size_t b);

 private:
  // What agent_before reads of one test.
  struct Key {
    std::uint32_t category = 0;
    double log_duration = 0.0;
    double log_smith = 0.0;
    std::uint8_t change_level = 0;
    // The prior's key (agent_prior.h), its name head the 8 name bytes after the prefix every name shares.
    PriorKey prior;
    std::string_view name;
  };
  // A pair state's learned preference as it decides a comparison.
  enum Decision : std::int8_t { kUnseen = -2, kSecondFirst = -1, kNoEvidence = 0, kFirstFirst = 1 };

  Decision decision(std::uint32_t state);

  const AgentModel& model_;
  PriorRule rule_;
  std::vector<Key> keys_;
  std::vector<Decision> decisions_;  // by pair state, filled on first use
};

// The agent's order of the tests (indices into views): comparator_sort with agent_before, the same merge
// over 24-byte keys moved through it: the prior's order is sorted once and each test carries
// its position in it (one integer compare for the fallback), and only category pairs with a learned state
// encode the pair; with no learned state at all, the prior's order is the answer without a merge
// (tests/core/tcp_agent_keyed_rank_test.cpp checks every order against comparator_sort with agent_before).
// `objective`: what the order is for, which decides the prior's history rule (smith_first).
std::vector<std::size_t> rank_by_agent(const AgentModel& model, std::span<const TestView> views, bool with_change = false,
                                       RankObjective objective = RankObjective::all_failures);

// rank_by_agent(model, views, true), and whether it differs from rank_by_agent(model, plain, false), `plain`
// being `views` with the change fields (change_level, change_score, change_evidence) zero: whether the change
// moved the agent's order. Both merges start from one sequence and make the same moves while they answer
// alike, and the first comparison they answer differently puts two tests of one merged run in opposite
// orders, which no later merge undoes; so one merge that also asks the question without the change (until
// the answers first differ) decides it, and the order without the change is sorted only for its prior,
// and not at all where that prior is the one the change chose (the history prior, or own_file_first with
// no test's own file changed).
struct ChangeRanking {
  std::vector<std::size_t> order;
  bool moved = false;
};
// `orders`, when given, keeps the prior orders sorted (prior_orders.h): bound to `views` here unless
// `views` are already the ones it holds (a caller that moved its views in). Both orders are whole orders
// (RankObjective::all_failures): what a cycle's evaluation compares.
ChangeRanking rank_by_agent_with_change(const AgentModel& model, std::span<const TestView> views,
                                        PriorOrders* orders = nullptr);

}  // namespace qprio::tcp
