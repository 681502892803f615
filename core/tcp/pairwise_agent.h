// The pairwise Q-agent over an AgentModel: training on one finished cycle's pairs (one-step episodes of the
// model's rl::PagedQTable, both actions rewarded by their APFDc effect) and the greedy comparator it yields,
// with latest_failure as the prior wherever a state lacks evidence. Training mutates the model (one
// writer); preference and comparison only read it and may run concurrently.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

#include "core/tcp/metrics.h"
#include "core/tcp/agent_model.h"
#include "core/tcp/pair_state.h"
#include "core/tcp/rank_objective.h"

namespace qprio::tcp {

class PriorOrders;  // prior_orders.h

// Training reads a cycle's labels as RankedOutcome (core/tcp/metrics.h), the type the metrics score.

// APFDc of the cycle with a just before b minus with b just before a: a first delays b's detection by d_a,
// b first delays a's by d_b, so the difference is (d_b·v_a − d_a·v_b) / (total time · failures). When the
// whole cycle took no time APFDc is APFD, and every duration counts as 1 (total time = test count).
double apfdc_gain(const RankedOutcome& a, const RankedOutcome& b, double total_time, std::size_t failures) noexcept;

// Learned preference for a before b when the state has evidence: n·(Q(s, a first) − Q(s, b first)), the
// summed gain over the state's n visits (its sign is that of the Q difference), once at least
// min_failing_cycles distinct failing cycles reached the state and the summed gain is at least evidence_z
// cycle-level standard errors from 0 (the pairs of one cycle share its failures, so a cycle, not a pair, is
// one observation). Empty otherwise. Antisymmetric: preference(b, a) == −preference(a, b).
std::optional<double> preference(const AgentModel& model, const TestView& a, const TestView& b) noexcept;
// The same for an already encoded pair state (preference(m, a, b) == state_preference(m, encode(a, b))).
std::optional<double> state_preference(const AgentModel& model, std::uint32_t state) noexcept;

// The latest_failure prior (history_rules.h), with new tests right after the tests whose last run failed
// (docs/agent.md, "New tests") and failures older than config.recency_horizon runs counted as no failure.
// Strict weak order.
bool prior_before(const AgentConfig& config, const TestView& a, const TestView& b) noexcept;
// The prior's sort position of a test before its tie-breaks (prior_before compares this, then the expected
// duration, then the runs since the last failure however old, kNeverFailed last, then the name).
std::uint64_t prior_rank(const AgentConfig& config, const TestView& v) noexcept;

// The calibrated Smith's rule (TestView::calibrated) as a strict weak order, ties by name.
bool calibrated_before(const TestView& a, const TestView& b) noexcept;

// Whether the prior follows the calibrated Smith's rule instead of latest_failure: once min_failing_cycles
// failing cycles were learned, the rule whose order scored better over them on the objective the order
// serves (rank_objective.h): the higher summed APFDc for a whole order, the smaller summed first-failure
// share for an order a subset is cut from; latest_failure on a tie.
bool smith_first(const AgentModel& model, RankObjective objective = RankObjective::all_failures) noexcept;

// The greedy agent as comparator: the learned preference where it has evidence, else the prior (the
// better-scoring of latest_failure and the calibrated Smith's rule, see smith_first).
// `with_change`: the ranking carries a change, so the prior is the one change_prior chose (agent_prior.h).
// `objective`: what the order is for, which decides the history rule (smith_first).
bool agent_before(const AgentModel& model, const TestView& a, const TestView& b, bool with_change = false,
                  RankObjective objective = RankObjective::all_failures) noexcept;

// Learns one finished cycle: every pair with a failure while they fit in max_pairs, else a seeded,
// importance-weighted sample (so the summed gains stay unbiased), then scores both prior rules on it (by APFDc and
// by first-failure share: AgentModel::rule_diff_sum, first_failure_diff_sum). A
// cycle without failures carries no APFDc information and trains no pair; every cycle still counts toward
// the project's failure rates (AgentModel::failure_prior). `cycle_index` seeds the sampling. Returns the pairs
// trained. Each pair (i, j) is one visit of its state and one of the mirrored state (j, i), and the cycle is
// one batch of the table's evidence (rl::EvidenceBatch).
// With `with_change` (the cycle carried a change) it also counts the change cells and scores the change
// priors' orders (agent_prior.h), taking those `orders` holds for these views (prior_orders.h).
std::size_t train_on_cycle(AgentModel& model, std::span<const TestView> views, std::span<const RankedOutcome> outcomes,
                           std::uint64_t cycle_index, bool with_change = false, PriorOrders* orders = nullptr);

}  // namespace qprio::tcp
