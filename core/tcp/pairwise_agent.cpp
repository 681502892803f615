#include "core/tcp/pairwise_agent.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "core/rl/paged_q_table.h"
#include "core/rl/rng.h"
#include "core/tcp/agent_prior.h"
#include "core/tcp/metrics.h"
#include "core/tcp/name_heads.h"
#include "core/tcp/prior_orders.h"

namespace qprio::tcp {

namespace {

// The agent's random stream of pair sampling per cycle, derived from its seed (rl::derive_seed).
constexpr std::uint64_t kPairSamplingStream = 1;

constexpr double kIndifferent = 1e-12;

}  // namespace

// Sort position of a test in the prior, before the duration and name tie-breaks: twice the runs since the
// last failure for known tests, so a new test can sit between two recency levels: 3, right after the tests
// whose last run failed (runs since failure 1) and before those that failed the run before (2).
std::uint64_t prior_rank(const AgentConfig& c, const TestView& v) noexcept {
  constexpr std::uint64_t kNewTest = 3;
  const std::uint64_t never = 2 * std::uint64_t{RuleKey::kNeverFailed};
  if (v.is_new) return kNewTest;
  return v.rule.runs_since_failure > c.recency_horizon ? never : 2 * std::uint64_t{v.rule.runs_since_failure};
}

double apfdc_gain(const RankedOutcome& a, const RankedOutcome& b, double total_time, std::size_t failures) noexcept {
  if (failures == 0 || total_time <= 0.0 || (!a.failed && !b.failed)) return 0.0;
  const double va = a.failed ? 1.0 : 0.0, vb = b.failed ? 1.0 : 0.0;
  return (b.duration * va - a.duration * vb) / (total_time * static_cast<double>(failures));
}

std::optional<double> preference(const AgentModel& m, const TestView& a, const TestView& b) noexcept {
  return state_preference(m, encode(a, b));
}

std::optional<double> state_preference(const AgentModel& m, std::uint32_t state) noexcept {
  const rl::StateValues& v = m.states.at(state);
  if (v.batches < m.config.min_failing_cycles) return std::nullopt;
  const double gain = v.gain_sum();
  if (std::fabs(gain) <= kIndifferent || std::fabs(gain) < m.config.evidence_z * std::sqrt(v.batch_gain_sq))
    return std::nullopt;
  return gain;
}

bool prior_before(const AgentConfig& c, const TestView& a, const TestView& b) noexcept {
  const std::uint64_t ra = prior_rank(c, a), rb = prior_rank(c, b);
  if (ra != rb) return ra < rb;
  if (a.rule.expected_duration != b.rule.expected_duration) return a.rule.expected_duration < b.rule.expected_duration;
  if (a.rule.runs_since_failure != b.rule.runs_since_failure) return a.rule.runs_since_failure < b.rule.runs_since_failure;
  return a.rule.name < b.rule.name;
}

bool calibrated_before(const TestView& a, const TestView& b) noexcept {
  if (a.calibrated != b.calibrated) return a.calibrated > b.calibrated;
  return a.rule.name < b.rule.name;
}

bool smith_first(const AgentModel& m, RankObjective objective) noexcept {
  // Greedy over the two rules once there is a little evidence: a rule that has found failures sooner over
  // every failing cycle so far is the better prior, and the per-cycle differences are too skewed (a few
  // cycles carry most of the gap) for a t-test to switch in time. Ties and too little evidence: latest_failure.
  const double smith_better_by =
      objective == RankObjective::first_failure ? m.first_failure_diff_sum : m.rule_diff_sum;
  return m.config.choose_rule && m.rule_cycles >= m.config.min_failing_cycles && smith_better_by > kIndifferent;
}

bool agent_before(const AgentModel& m, const TestView& a, const TestView& b, bool with_change,
                  RankObjective objective) noexcept {
  if (auto p = preference(m, a, b)) return *p > 0;
  const PriorRule rule = prior_rule(m, with_change, objective);
  // Heads of 0: compare_prior then reads the names, which orders them as the heads would.
  return compare_prior(rule, prior_key(m.config, rule, a, 0), a.rule.name, prior_key(m.config, rule, b, 0), b.rule.name) < 0;
}

namespace {
// The history prior's APFDc and first-failure share on a failing cycle, as score_change_priors found them:
// the order of one of the two rules score_prior_rules scores (the calibrated Smith's rule when `smith`, else
// latest_failure), so that rule's sort is not repeated. Set only when no two tests tie on the whole key (name
// included): then the order is the one every sort gives.
struct HistoryScore {
  bool known = false;
  bool smith = false;
  double apfdc = 0.0;
  double first_failure_share = 0.0;
};
std::size_t train_pairs(AgentModel& m, std::span<const TestView> views, std::span<const RankedOutcome> outcomes,
                        std::uint64_t cycle_index, const HistoryScore& history);
HistoryScore score_change_priors(AgentModel& m, std::span<const TestView> views, std::span<const RankedOutcome> outcomes,
                                 PriorOrders* orders);
}  // namespace

std::size_t train_on_cycle(AgentModel& m, std::span<const TestView> views, std::span<const RankedOutcome> outcomes,
                           std::uint64_t cycle_index, bool with_change, PriorOrders* orders) {
  // Before train_pairs: the priors as they stood.
  const HistoryScore history = with_change ? score_change_priors(m, views, outcomes, orders) : HistoryScore{};
  const std::size_t trained = train_pairs(m, views, outcomes, cycle_index, history);
  if (with_change)
    for (std::size_t i = 0; i < outcomes.size(); ++i) {
      AgentModel::ChangeCell& cell = m.change_cells[change_cell(views[i])];
      cell.runs += 1.0;
      cell.failures += outcomes[i].failed ? 1.0 : 0.0;
    }
  // Every cycle, failing or not, says how often this project's tests fail, and how often on a first run;
  // counted after the cycle's own training, so that only used earlier cycles.
  for (std::size_t i = 0; i < outcomes.size(); ++i) {
    ++m.runs_seen;
    m.failures_seen += outcomes[i].failed ? 1 : 0;
    if (views[i].is_new) {
      ++m.first_runs_seen;
      m.first_failures_seen += outcomes[i].failed ? 1 : 0;
    }
  }
  return trained;
}

namespace {
// The change priors' orders of a failing cycle with a change, each scored on its verdicts (APFDc): each
// prior's order from `orders` when it holds these views (the ranking of the same POST sorted it), else
// sorted here. own_file_first is the history prior's order when no test's own file changed (every key in
// one tier), so that order is scored once.
HistoryScore score_change_priors(AgentModel& m, std::span<const TestView> views, std::span<const RankedOutcome> outcomes,
                                 PriorOrders* orders) {
  const std::size_t n = outcomes.size();
  bool failing = false;
  for (const RankedOutcome& o : outcomes) failing = failing || o.failed;
  if (!failing || n < 2) return {};
  double total = 0.0;
  for (const RankedOutcome& o : outcomes) total += o.duration;
  const bool any_own =
      std::any_of(views.begin(), views.end(), [](const TestView& v) { return (v.change_level & kOwnLevel) != 0; });
  const bool cached = orders != nullptr && orders->bound_to(m.config, views);
  PriorOrder sorted;
  std::vector<RankedOutcome> ranked(n);
  const bool smith = smith_first(m);
  HistoryScore history{false, smith, 0.0, 0.0};
  for (std::size_t k = 0; k < kChangePriors; ++k) {
    const auto prior = static_cast<ChangePrior>(k);
    if (prior == ChangePrior::own_file_first && !any_own) {
      m.change_rule_sum[k] += history.apfdc;
      continue;
    }
    const PriorRule rule{prior, smith};
    if (!cached) sorted = prior_order(m.config, rule, views);
    const PriorOrder& sorted_here = cached ? orders->order(rule) : sorted;
    const std::span<const std::uint32_t> order = sorted_here.order;
    for (std::size_t p = 0; p < n; ++p) {
      ranked[p] = outcomes[order[p]];
      if (total <= 0.0) ranked[p].duration = 1.0;  // a cycle that took no time: APFDc is APFD
    }
    const double score = apfdc(ranked).value_or(0.0);
    if (prior == ChangePrior::history)
      history = HistoryScore{sorted_here.distinct, smith, score, first_failure_share(ranked).value_or(1.0)};
    m.change_rule_sum[k] += score;
  }
  ++m.change_rule_cycles;
  return history;
}

// A cycle's labels as training reads them: its failing tests and its total time. A failing cycle that took
// no time scores as APFD, every test weighing 1 (its outcomes then come from `unit`).
struct CycleLabels {
  std::span<const RankedOutcome> given;
  std::vector<std::uint32_t> failing;
  double total = 0.0;
  std::vector<RankedOutcome> unit;

  std::span<const RankedOutcome> outcomes() const noexcept { return unit.empty() ? given : std::span(unit); }
  // Whether the cycle says anything about an order: a failure among at least two tests.
  bool trains() const noexcept { return !failing.empty() && given.size() >= 2; }
};

CycleLabels labels_of(std::span<const RankedOutcome> outcomes) {
  CycleLabels c;
  c.given = outcomes;
  for (std::size_t i = 0; i < outcomes.size(); ++i) {
    c.total += outcomes[i].duration;
    if (outcomes[i].failed) c.failing.push_back(static_cast<std::uint32_t>(i));
  }
  if (c.trains() && c.total <= 0.0) {
    c.unit.assign(outcomes.begin(), outcomes.end());
    for (RankedOutcome& o : c.unit) o.duration = 1.0;
    c.total = static_cast<double>(outcomes.size());
  }
  return c;
}

// Visits the pairs of a failing cycle with a failure: every one while they fit in max_pairs, else a seeded,
// importance-weighted sample (so every summed gain stays an unbiased estimate of the exact one). Calls
// visit(i, j, weight). Returns the pairs visited.
template <class Visit>
std::size_t for_each_failure_pair(const AgentModel& m, const CycleLabels& c, std::uint64_t cycle_index, Visit&& visit) {
  const std::size_t n = c.given.size(), f = c.failing.size();
  const std::uint64_t exact = static_cast<std::uint64_t>(f) * (n - f) + static_cast<std::uint64_t>(f) * (f - 1) / 2;
  if (exact <= m.config.max_pairs) {
    std::vector<std::uint8_t> is_failing(n, 0);
    for (std::uint32_t i : c.failing) is_failing[i] = 1;
    for (std::uint32_t i : c.failing)
      for (std::uint32_t j = 0; j < n; ++j)
        if (j != i && (!is_failing[j] || j > i)) visit(i, j, 1.0);
    return static_cast<std::size_t>(exact);
  }
  // Each draw: a failing test, then any other test. A pair of two failing tests can be drawn from either
  // end, so it weighs half.
  rl::Rng rng(rl::derive_seed(rl::derive_seed(m.config.seed, kPairSamplingStream), cycle_index));
  const std::uint32_t draws = m.config.max_pairs;
  const double w = static_cast<double>(f) * static_cast<double>(n - 1) / draws;
  for (std::uint32_t k = 0; k < draws; ++k) {
    const std::uint32_t i = c.failing[rng.below(f)];
    auto j = static_cast<std::uint32_t>(rng.below(n - 1));
    if (j >= i) ++j;
    visit(i, j, c.given[j].failed ? 0.5 * w : w);
  }
  return draws;
}

// The cycle's pairs learned into the table as one batch of evidence, and the decisions kept in step.
std::size_t learn_pairs(AgentModel& m, std::span<const TestView> views, const CycleLabels& c, std::uint64_t cycle_index) {
  const bool decisions_were_current = m.decisions_current();
  rl::EvidenceBatch batch(m.states, 2 * std::size_t{m.config.max_pairs});
  const double failures = static_cast<double>(c.failing.size());
  const std::span<const RankedOutcome> outcomes = c.outcomes();
  const std::size_t trained = for_each_failure_pair(m, c, cycle_index, [&](std::uint32_t i, std::uint32_t j, double weight) {
    const RankedOutcome& a = outcomes[i];
    const RankedOutcome& b = outcomes[j];
    const double scale = weight / (c.total * failures);
    // Action 1 puts i first and delays j's detection by d_i; action 0 delays i's by d_j. Their difference
    // is weight * apfdc_gain(a, b, total, f).
    const double r1 = -(b.failed ? a.duration : 0.0) * scale, r0 = -(a.failed ? b.duration : 0.0) * scale;
    const std::uint32_t s = encode(views[i], views[j]);
    batch.learn(s, r0, r1);
    batch.learn(mirror(s), r1, r0);  // the mirrored pair (j, i): its "a first" puts j first
  });
  const std::span<const std::uint32_t> reached = batch.close();
  if (decisions_were_current)
    m.update_decisions(reached);
  else
    m.refresh_decisions();
  return trained;
}

// The two rules' orders of this cycle, scored on its verdicts: one paired observation of which is better,
// for each objective (rank_objective.h): by APFDc and by the share of the cycle's time spent up to the first
// failure. Each is the history prior's prior_order under that rule (the ranking's own sort on flat keys, so
// a 100,000-test cycle stays cheap); the one the history prior followed is already scored when the change
// priors were.
void score_prior_rules(AgentModel& m, std::span<const TestView> views, std::span<const RankedOutcome> outcomes,
                       const HistoryScore& history) {
  std::vector<RankedOutcome> ranked(outcomes.size());
  const auto score_of = [&](bool smith) {
    if (history.known && history.smith == smith) return std::pair(history.apfdc, history.first_failure_share);
    const PriorOrder sorted = prior_order(m.config, PriorRule{ChangePrior::history, smith}, views);
    for (std::size_t k = 0; k < ranked.size(); ++k) ranked[k] = outcomes[sorted.order[k]];
    return std::pair(apfdc(ranked).value_or(0.0), first_failure_share(ranked).value_or(1.0));
  };
  const auto [calibrated, calibrated_first] = score_of(true);
  const auto [latest, latest_first] = score_of(false);
  const double d = calibrated - latest;
  ++m.rule_cycles;
  m.rule_diff_sum += d;
  m.rule_diff_sq += d * d;
  m.first_failure_diff_sum += latest_first - calibrated_first;
}

std::size_t train_pairs(AgentModel& m, std::span<const TestView> views, std::span<const RankedOutcome> outcomes,
                        std::uint64_t cycle_index, const HistoryScore& history) {
  const CycleLabels labels = labels_of(outcomes);
  if (!labels.trains()) return 0;
  const std::size_t trained = learn_pairs(m, views, labels, cycle_index);
  score_prior_rules(m, views, labels.outcomes(), history);
  ++m.failing_cycles;
  m.pairs_trained += trained;
  return trained;
}
}  // namespace

}  // namespace qprio::tcp
