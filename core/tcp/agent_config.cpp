#include "core/tcp/agent_config.h"

#include <cmath>

namespace qprio::tcp {

namespace {
void require(bool ok, const char* field, const char* range) {
  if (!ok) throw ConfigError(std::string("agent config: ") + field + " must be " + range);
}
bool in(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }
}  // namespace

void AgentConfig::validate() const {
  require(in(alpha, 0.0, 1.0) && alpha > 0.0, "alpha", "in (0, 1]");
  require(in(gamma, 0.0, 1.0) && gamma < 1.0, "gamma", "in [0, 1)");
  require(in(epsilon, 0.0, 1.0), "epsilon", "in [0, 1]");
  require(in(tie_reward, 0.0, 1.0), "tie_reward", "in [0, 1]");
  require(in(alpha_floor, 0.0, 1.0), "alpha_floor", "in [0, 1]");
  require(step_rule == StepRule::constant || step_rule == StepRule::inverse_visits, "step_rule", "known");
  require(ranking == RankingRule::comparator_sort || ranking == RankingRule::preference_sum, "ranking", "known");
  require(min_failing_cycles >= 1 && min_failing_cycles <= 1'000'000, "min_failing_cycles", "in [1, 1000000]");
  require(in(evidence_z, 0.0, 100.0), "evidence_z", "in [0, 100]");
  require(static_cast<std::uint8_t>(new_tests) <= 3, "new_tests", "known");
  require(recency_horizon >= 1, "recency_horizon", ">= 1");
  require(episodes >= 1 && episodes <= 1000, "episodes", "in [1, 1000]");
  require(max_pairs >= 1 && max_pairs <= 10'000'000, "max_pairs", "in [1, 10000000]");
  require(partners_per_failure >= 1 && partners_per_failure <= 100'000, "partners_per_failure", "in [1, 100000]");
  require(preference_sum_cap >= 2 && preference_sum_cap <= 100'000, "preference_sum_cap", "in [2, 100000]");
}

}  // namespace qprio::tcp
