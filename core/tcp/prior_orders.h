// PriorOrders: the orders of one list of tests (their TestViews) under the agent's priors (agent_prior.h),
// each sorted once. prior_order is the one sort: compare_prior on the prior's keys, ties by index, the
// order a ranking falls back on (agent_ranking.h) and the order score_change_priors scores
// (pairwise_agent.h). A POST that ranks a cycle with its change (the change prior's order, and the history
// prior's for change_moved_order) and then learns it (every change prior scored on its verdicts) sorts each
// prior once: the ranking fills a PriorOrders bound to its views, and the learning takes from it the
// orders of the same views instead of sorting them again; the priors that put a change key before the
// history prior's key are regrouped from the history prior's order (regrouped_prior_order). It is bound
// to a copy of the views and the config, so a caller with other views (another model, other tests,
// another change) is told it has nothing for them. Not thread-safe: one request's.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "core/tcp/agent_config.h"
#include "core/tcp/agent_prior.h"
#include "core/tcp/pair_state.h"

namespace qprio::tcp {

// The indices of `views` in the order of `rule`'s keys (compare_prior, then index); each test's position
// in it, tests that tie on the whole key (name included) sharing one; and whether none tie (then it is
// the one order any sort of these keys gives).
struct PriorOrder {
  std::vector<std::uint32_t> order;
  std::vector<std::uint32_t> positions;  // by index into views
  bool distinct = true;
};
PriorOrder prior_order(const AgentConfig& config, const PriorRule& rule, std::span<const TestView> views);
// The same order for the priors whose key is a change key before the history prior's whole key
// (own_file_first, own_then_evidence), taken from `history`, the history prior's prior_order of the same
// views under the same `rule.smith`: a sort on the change key and the history position, no name compared.
PriorOrder regrouped_prior_order(const PriorRule& rule, const PriorOrder& history, std::span<const TestView> views);

class PriorOrders {
 public:
  // Forgets every order and binds to `views` (a ranking's own, moved in) and a copy of `config`. The names
  // the views point to must outlive the binding.
  void bind(const AgentConfig& config, std::vector<TestView> views);
  // The views and config bound.
  std::span<const TestView> views() const noexcept { return views_; }
  const AgentConfig& config() const noexcept { return config_; }
  // Whether the views and config bound equal these, field by field.
  bool bound_to(const AgentConfig& config, std::span<const TestView> views) const noexcept;
  // prior_order of the views bound under `rule`, sorted on first use; valid until the next bind.
  const PriorOrder& order(const PriorRule& rule);

 private:
  static std::size_t slot(const PriorRule& rule) noexcept {
    return static_cast<std::size_t>(rule.prior) * 2 + (rule.smith ? 1 : 0);
  }
  AgentConfig config_;
  std::vector<TestView> views_;
  std::array<PriorOrder, 2 * kChangePriors> orders_;
  std::array<bool, 2 * kChangePriors> sorted_{};
};

}  // namespace qprio::tcp
