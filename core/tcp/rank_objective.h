// RankObjective: what an order is for, which decides the rule the agent's prior follows wherever no learned
// pair preference does. A whole order is judged by how soon it finds every failure (APFDc). A subset is cut
// from the front of the order, and it catches a failing cycle only if the cycle's first failure falls
// inside it: so an order a subset is cut from is judged by how soon it reaches the first failure. The two
// can prefer different rules (Smith's rule can win on APFDc by putting short failing tests early while
// latest_failure reaches the first failure sooner by putting a long one that just failed first), so the
// model scores both rules on both (AgentModel::rule_diff_sum, AgentModel::first_failure_diff_sum). A plain
// value; thread-safe.
#pragma once

#include <cstdint>

namespace qprio::tcp {

enum class RankObjective : std::uint8_t {
  all_failures,   // the whole order runs: the rule with the higher summed APFDc
  first_failure,  // a subset of it runs (a time budget, a time share, a confidence target): the rule that
                  // reached the first failure sooner, in summed shares of the cycle's test time
};

}  // namespace qprio::tcp
