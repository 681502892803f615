#include "core/tcp/agent_prior.h"

#include "core/tcp/change_signals.h"
#include "core/tcp/name_heads.h"
#include "core/tcp/pairwise_agent.h"

namespace qprio::tcp {

namespace {
constexpr double kIndifferent = 1e-12;
}  // namespace

ChangePrior change_prior(const AgentModel& m, bool with_change) noexcept {
  if (!with_change || m.change_rule_cycles < m.config.min_failing_cycles) return ChangePrior::history;
  std::size_t best = 0;
  for (std::size_t k = 1; k < kChangePriors; ++k)
    if (m.change_rule_sum[k] > m.change_rule_sum[best] + kIndifferent) best = k;
  return static_cast<ChangePrior>(best);
}

std::size_t change_cell(const TestView& v) noexcept {
  const std::uint8_t level = v.change_level;
  const std::size_t own = (level & kOwnLevel) ? 1 : 0;
  const std::size_t part = (own * kLevelsPerSignal + co_failure_level(level)) * kLevelsPerSignal + names_level(level);
  return part * AgentModel::kRecencyBuckets + recency_bucket(v);
}

PriorRule prior_rule(const AgentModel& m, bool with_change, RankObjective objective) noexcept {
  return PriorRule{change_prior(m, with_change), smith_first(m, objective)};
}

}  // namespace qprio::tcp
