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

PriorRule prior_rule(const AgentModel& m, bool with_change) noexcept {
  return PriorRule{change_prior(m, with_change), smith_first(m)};
}

PriorKey prior_key(const AgentConfig& c, const PriorRule& rule, const TestView& v, std::uint64_t head) noexcept {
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
    return k;
  }
  if (rule.prior == ChangePrior::own_file_first) k.tier = (v.change_level & kOwnLevel) ? 0 : 1;
  if (rule.smith) {
    k.first = v.calibrated;
  } else {
    k.first = rank;
    k.second = v.rule.expected_duration;
  }
  return k;
}

int compare_prior(const PriorRule& rule, const PriorKey& x, std::string_view x_name, const PriorKey& y,
                  std::string_view y_name) noexcept {
  if (x.tier != y.tier) return x.tier < y.tier ? -1 : 1;
  if (x.first != y.first) return (rule.higher_first() ? x.first > y.first : x.first < y.first) ? -1 : 1;
  if (x.second != y.second) return x.second < y.second ? -1 : 1;
  if (x.third != y.third) return x.third < y.third ? -1 : 1;
  if (x.head != y.head) return x.head < y.head ? -1 : 1;
  return x_name.compare(y_name);
}

}  // namespace qprio::tcp
