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
  require(min_failing_cycles >= 1 && min_failing_cycles <= 1'000'000, "min_failing_cycles", "in [1, 1000000]");
  require(in(evidence_z, 0.0, 100.0), "evidence_z", "in [0, 100]");
  require(recency_horizon >= 1, "recency_horizon", ">= 1");
  require(max_pairs >= 1 && max_pairs <= 10'000'000, "max_pairs", "in [1, 10000000]");
}

}  // namespace qprio::tcp
