// AgentPrior: the order the pairwise agent falls back on wherever its learned pair states lack evidence,
// as one flat key per test. Without a change it is the history prior: latest_failure (prior_rank, then
// expected duration, then runs since the last failure however old, then name: among equally long tests
// without a recent failure one that failed once goes before one that never failed, where a name would
// otherwise decide; with unit durations that is most of the order), or the calibrated Smith's rule once
// that scored better (smith_first) on what the order is for (rank_objective.h): APFDc for a whole order, the
// share of time to the first failure for an order a subset is cut from.
// A ranking that carries a change follows one of three priors (ChangePrior), whichever had the highest
// summed APFDc over the project's earlier failing cycles with a change (AgentModel::change_rule_sum), the
// history prior until min_failing_cycles of them were learned and on every tie:
//   history           the history prior, the change ignored;
//   own_file_first    the tests whose own file changed first, each group in the history prior's order;
//   change_calibrated Smith's rule with the change-calibrated failure probability of the test's cell
//                     (its change level x its failure recency, AgentModel::change_probability), ties in
//                     the history prior's order.
// So a project whose changes do not predict its failures keeps its history order, and one without
// changes ranks exactly as before changes were read. Pure functions; thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "core/tcp/agent_model.h"
#include "core/tcp/change_signals.h"
#include "core/tcp/pair_state.h"
#include "core/tcp/pairwise_agent.h"
#include "core/tcp/rank_objective.h"

namespace qprio::tcp {

enum class ChangePrior : std::uint8_t { history = 0, own_file_first = 1, change_calibrated = 2, own_then_evidence = 3 };
inline constexpr std::size_t kChangePriors = 4;

// The prior a ranking follows; `with_change`: the ranking carries a non-empty change.
ChangePrior change_prior(const AgentModel& model, bool with_change) noexcept;

// The change cell of a test (AgentModel::change_cells): its change level's parts x its recency bucket.
std::size_t change_cell(const TestView& view) noexcept;

// One test's prior key under a prior; compare_prior orders two keys (< 0: x first), the name deciding last.
struct PriorKey {
  std::uint8_t tier = 0;   // lower first (own_file_first: 0 for an own-file test)
  double first = 0.0;      // higher first when higher_first, else lower first
  double second = 0.0;     // lower first
  double third = 0.0;      // lower first
  double fourth = 0.0;     // lower first
  std::uint64_t head = 0;  // NameHeads head of the name
};
struct PriorRule {
  ChangePrior prior = ChangePrior::history;
  bool smith = false;  // smith_first(model, objective)
  bool higher_first() const noexcept {
    return smith || prior == ChangePrior::change_calibrated || prior == ChangePrior::own_then_evidence;
  }
};
// `objective`: what the order is for, which decides `smith` (smith_first).
PriorRule prior_rule(const AgentModel& model, bool with_change,
                     RankObjective objective = RankObjective::all_failures) noexcept;
// Both inline: the large sorts call them once per comparison (a call into another file cost a 100,000-test
// prioritize 15%).
inline PriorKey prior_key(const AgentConfig& config, const PriorRule& rule, const TestView& view,
                          std::uint64_t head) noexcept;
// Three-way, names compared last (equal heads: the full names).
inline int compare_prior(const PriorRule& rule, const PriorKey& x, std::string_view x_name, const PriorKey& y,
                         std::string_view y_name) noexcept;

inline PriorKey prior_key(const AgentConfig& c, const PriorRule& rule, const TestView& v, std::uint64_t head) noexcept {
  PriorKey k;
  k.head = head;
  // prior_rank is below 2^34: exact as a double.
  const double rank = static_cast<double>(prior_rank(c, v));
  if (rule.prior == ChangePrior::change_calibrated) {
    k.first = v.change_score;
    k.second = -v.change_evidence;
    k.third = rule.smith ? -v.calibrated : rank;
    return k;
  }
  if (rule.prior == ChangePrior::own_then_evidence) {
    k.tier = (v.change_level & kOwnLevel) ? 0 : 1;
    k.first = v.change_evidence;
    k.second = rule.smith ? -v.calibrated : rank;
    k.third = rule.smith ? 0.0 : v.rule.expected_duration;
    k.fourth = rule.smith ? 0.0 : static_cast<double>(v.rule.runs_since_failure);
    return k;
  }
  if (rule.prior == ChangePrior::own_file_first) k.tier = (v.change_level & kOwnLevel) ? 0 : 1;
  if (rule.smith) {
    k.first = v.calibrated;
  } else {
    k.first = rank;
    k.second = v.rule.expected_duration;
    k.third = static_cast<double>(v.rule.runs_since_failure);
  }
  return k;
}

inline int compare_prior(const PriorRule& rule, const PriorKey& x, std::string_view x_name, const PriorKey& y,
                  std::string_view y_name) noexcept {
  if (x.tier != y.tier) return x.tier < y.tier ? -1 : 1;
  if (x.first != y.first) return (rule.higher_first() ? x.first > y.first : x.first < y.first) ? -1 : 1;
  if (x.second != y.second) return x.second < y.second ? -1 : 1;
  if (x.third != y.third) return x.third < y.third ? -1 : 1;
  if (x.fourth != y.fourth) return x.fourth < y.fourth ? -1 : 1;
  if (x.head != y.head) return x.head < y.head ? -1 : 1;
  return x_name.compare(y_name);
}



}  // namespace qprio::tcp
