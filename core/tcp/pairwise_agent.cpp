#include "core/tcp/pairwise_agent.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/rl/rng.h"
#include "core/tcp/agent_prior.h"
#include "core/tcp/agent_ranking.h"
#include "core/tcp/comparator_sort.h"
#include "core/tcp/metrics.h"
#include "core/tcp/name_heads.h"

namespace qprio::tcp {

namespace {

// The agent's random streams, derived from its seed (rl::derive_seed): pair sampling per cycle, and the
// opponents of the preference-sum ranking per cycle size.
constexpr std::uint64_t kPairSamplingStream = 1;
constexpr std::uint64_t kOpponentSamplingStream = 2;


constexpr double kIndifferent = 1e-12;

}  // namespace

// Sort position of a test in the prior, before the duration and name tie-breaks: twice the runs since the
// last failure for known tests, so a new test can sit between two recency levels.
std::uint64_t prior_rank(const AgentConfig& c, const TestView& v) noexcept {
  const std::uint64_t never = 2 * std::uint64_t{RuleKey::kNeverFailed};
  if (!v.is_new) return v.rule.runs_since_failure > c.recency_horizon ? never : 2 * std::uint64_t{v.rule.runs_since_failure};
  switch (c.new_tests) {
    case NewTestPlacement::first: return 0;
    case NewTestPlacement::after_last_failed: return 3;  // after runs-since-failure 1, before 2
    case NewTestPlacement::last: return never + 1;
    case NewTestPlacement::with_never_failed: break;
  }
  return never;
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
  const StateStats& st = m.states.at(state);
  if (st.cycles < m.config.min_failing_cycles) return std::nullopt;
  const double gain = st.a_first - st.b_first;
  if (std::fabs(gain) <= kIndifferent || std::fabs(gain) < m.config.evidence_z * std::sqrt(st.cycle_sq))
    return std::nullopt;
  return gain;
}

bool prior_before(const AgentConfig& c, const TestView& a, const TestView& b) noexcept {
  const std::uint64_t ra = prior_rank(c, a), rb = prior_rank(c, b);
  if (ra != rb) return ra < rb;
  if (a.rule.expected_duration != b.rule.expected_duration) return a.rule.expected_duration < b.rule.expected_duration;
  return a.rule.name < b.rule.name;
}

bool smith_before(const TestView& a, const TestView& b) noexcept {
  if (a.smith != b.smith) return a.smith > b.smith;
  return a.rule.name < b.rule.name;
}

bool calibrated_before(const TestView& a, const TestView& b) noexcept {
  if (a.calibrated != b.calibrated) return a.calibrated > b.calibrated;
  return a.rule.name < b.rule.name;
}

bool smith_first(const AgentModel& m) noexcept {
  // Greedy over the two rules once there is a little evidence: a rule that has found failures sooner over
  // every failing cycle so far is the better prior, and the per-cycle differences are too skewed (a few
  // cycles carry most of the gap) for a t-test to switch in time. Ties and too little evidence: latest_failure.
  return m.config.choose_rule && m.rule_cycles >= m.config.min_failing_cycles && m.rule_diff_sum > kIndifferent;
}

bool agent_before(const AgentModel& m, const TestView& a, const TestView& b, bool with_change) noexcept {
  if (auto p = preference(m, a, b)) return *p > 0;
  const PriorRule rule = prior_rule(m, with_change);
  // Heads of 0: compare_prior then reads the names, which orders them as the heads would.
  return compare_prior(rule, prior_key(m.config, rule, a, 0), a.rule.name, prior_key(m.config, rule, b, 0), b.rule.name) < 0;
}

namespace {
std::size_t train_pairs(AgentModel& m, std::span<const TestView> views, std::span<const RankedOutcome> outcomes,
                        std::uint64_t cycle_index);
void score_change_priors(AgentModel& m, std::span<const TestView> views, std::span<const RankedOutcome> outcomes);
}  // namespace

std::size_t train_on_cycle(AgentModel& m, std::span<const TestView> views, std::span<const RankedOutcome> outcomes,
                           std::uint64_t cycle_index, bool with_change) {
  if (with_change) score_change_priors(m, views, outcomes);  // before train_pairs: the priors as they stood
  const std::size_t trained = train_pairs(m, views, outcomes, cycle_index);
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
// The three change priors' orders of a failing cycle with a change, each scored on its verdicts (APFDc).
void score_change_priors(AgentModel& m, std::span<const TestView> views, std::span<const RankedOutcome> outcomes) {
  const std::size_t n = outcomes.size();
  bool failing = false;
  for (const RankedOutcome& o : outcomes) failing = failing || o.failed;
  if (!failing || n < 2) return;
  double total = 0.0;
  for (const RankedOutcome& o : outcomes) total += o.duration;
  const NameHeads heads = NameHeads::of(n, [&](std::size_t i) { return views[i].rule.name; });
  std::vector<std::uint32_t> order(n);
  std::vector<PriorKey> keys(n);
  std::vector<RankedOutcome> ranked(n);
  const bool smith = smith_first(m);
  for (std::size_t k = 0; k < kChangePriors; ++k) {
    const PriorRule rule{static_cast<ChangePrior>(k), smith};
    for (std::uint32_t i = 0; i < n; ++i) {
      keys[i] = prior_key(m.config, rule, views[i], heads.head(views[i].rule.name));
      order[i] = i;
    }
    std::sort(order.begin(), order.end(), [&](std::uint32_t x, std::uint32_t y) {
      const int c = compare_prior(rule, keys[x], views[x].rule.name, keys[y], views[y].rule.name);
      return c != 0 ? c < 0 : x < y;
    });
    for (std::size_t p = 0; p < n; ++p) {
      ranked[p] = outcomes[order[p]];
      if (total <= 0.0) ranked[p].duration = 1.0;  // a cycle that took no time: APFDc is APFD
    }
    m.change_rule_sum[k] += apfdc(ranked).value_or(0.0);
  }
  ++m.change_rule_cycles;
}

std::size_t train_pairs(AgentModel& m, std::span<const TestView> views, std::span<const RankedOutcome> outcomes,
                        std::uint64_t cycle_index) {
  const std::size_t n = outcomes.size();
  std::vector<std::uint32_t> failing;
  double total = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    total += outcomes[i].duration;
    if (outcomes[i].failed) failing.push_back(static_cast<std::uint32_t>(i));
  }
  const std::size_t f = failing.size();
  if (f == 0 || n < 2) return 0;
  // A cycle that took no time: APFDc is APFD there, every test weighs 1.
  const bool unit = total <= 0.0;
  std::vector<RankedOutcome> unit_outcomes;
  if (unit) {
    unit_outcomes.assign(outcomes.begin(), outcomes.end());
    for (auto& o : unit_outcomes) o.duration = 1.0;
    outcomes = unit_outcomes;
    total = static_cast<double>(n);
  }

  // The cycle's gain per state, folded into the evidence once at the end: one cycle is one observation.
  // Dense scratch by state, kept per thread and cleared where this cycle wrote it: no allocation and no
  // clearing of the whole table per cycle.
  const std::size_t states = m.states.states();
  thread_local std::vector<double> gain;
  thread_local std::vector<std::uint8_t> mark;
  thread_local std::vector<std::uint32_t> touched;
  if (gain.size() < states) {
    gain.assign(states, 0.0);
    mark.assign(states, 0);
  }
  for (std::uint32_t s : touched) {  // a cycle that threw half-way (out of memory) left these written
    gain[s] = 0.0;
    mark[s] = 0;
  }
  touched.clear();
  const bool decisions_were_current = m.decisions_current();
  touched.reserve(std::min<std::size_t>(states, 2 * std::size_t{m.config.max_pairs}));  // no growth in the pair loop
  std::size_t trained = 0;
  auto learn_pair = [&](std::uint32_t i, std::uint32_t j, double weight) {
    const std::uint32_t s = encode(views[i], views[j]), ms = mirror(s);
    const RankedOutcome& a = outcomes[i];
    const RankedOutcome& b = outcomes[j];
    const double scale = weight / (total * static_cast<double>(f));
    // Action 1 puts i first and delays j's detection by d_i; action 0 delays i's by d_j. Their difference
    // is weight * apfdc_gain(a, b, total, f).
    const double r1 = -(b.failed ? a.duration : 0.0) * scale, r0 = -(a.failed ? b.duration : 0.0) * scale;
    StateStats& direct = m.states.write(s);
    direct.a_first += r1;
    direct.b_first += r0;
    StateStats& mirrored = m.states.write(ms);  // the mirrored pair (j, i): its "a first" puts j first
    mirrored.a_first += r0;
    mirrored.b_first += r1;
    gain[s] += r1 - r0;
    gain[ms] -= r1 - r0;
    for (std::uint32_t t : {s, ms})
      if (!mark[t]) {
        mark[t] = 1;
        touched.push_back(t);
      }
    ++trained;
  };

  const std::uint64_t exact = static_cast<std::uint64_t>(f) * (n - f) + static_cast<std::uint64_t>(f) * (f - 1) / 2;
  if (exact <= m.config.max_pairs) {
    std::vector<std::uint8_t> is_failing(n, 0);
    for (std::uint32_t i : failing) is_failing[i] = 1;
    for (std::uint32_t i : failing)
      for (std::uint32_t j = 0; j < n; ++j)
        if (j != i && (!is_failing[j] || j > i)) learn_pair(i, j, 1.0);
  } else {
    // Each draw: a failing test, then any other test. A pair of two failing tests can be drawn from either
    // end, so it weighs half; the weights make every summed gain an unbiased estimate of the exact one.
    rl::Rng rng(rl::derive_seed(rl::derive_seed(m.config.seed, kPairSamplingStream), cycle_index));
    const std::uint32_t draws = m.config.max_pairs;
    const double w = static_cast<double>(f) * static_cast<double>(n - 1) / draws;
    for (std::uint32_t k = 0; k < draws; ++k) {
      const std::uint32_t i = failing[rng.below(f)];
      auto j = static_cast<std::uint32_t>(rng.below(n - 1));
      if (j >= i) ++j;
      learn_pair(i, j, outcomes[j].failed ? 0.5 * w : w);
    }
  }
  for (std::uint32_t s : touched) {
    StateStats& st = m.states.write(s);
    if (st.cycles < 0xffffffffu) ++st.cycles;
    st.cycle_sq += gain[s] * gain[s];
    gain[s] = 0.0;
    mark[s] = 0;
  }
  if (decisions_were_current)
    m.update_decisions(touched);
  else
    m.refresh_decisions();
  // The two rules' orders of this cycle, scored on its verdicts: one paired observation of which is better.
  // Sorted on flat keys (not through the views) so a 100,000-test cycle stays cheap: each rule's keys, then
  // the name's head (NameHeads), then the name itself, which is what both rules end in.
  {
    struct Keyed {
      double primary;
      double secondary;
      std::uint64_t head;
      std::uint32_t index;
    };
    const NameHeads heads = NameHeads::of(n, [&](std::size_t i) { return views[i].rule.name; });
    std::vector<Keyed> keyed(n);
    std::vector<RankedOutcome> ranked(n);
    auto apfdc_of = [&](auto&& key) {
      for (std::uint32_t i = 0; i < n; ++i) {
        const auto [p, q] = key(views[i]);
        keyed[i] = {p, q, heads.head(views[i].rule.name), i};
      }
      std::sort(keyed.begin(), keyed.end(), [&](const Keyed& x, const Keyed& y) {
        if (x.primary != y.primary) return x.primary < y.primary;
        if (x.secondary != y.secondary) return x.secondary < y.secondary;
        return NameHeads::before(x.head, views[x.index].rule.name, y.head, views[y.index].rule.name);
      });
      for (std::size_t k = 0; k < n; ++k) ranked[k] = {outcomes[keyed[k].index].failed, outcomes[keyed[k].index].duration};
      return apfdc(ranked).value_or(0.0);
    };
    // calibrated_before and prior_before as keys (prior_rank is below 2^34, exact as a double).
    const double d = apfdc_of([](const TestView& v) { return std::pair{-v.calibrated, 0.0}; }) -
                     apfdc_of([&](const TestView& v) {
                       return std::pair{static_cast<double>(prior_rank(m.config, v)), v.rule.expected_duration};
                     });
    ++m.rule_cycles;
    m.rule_diff_sum += d;
    m.rule_diff_sq += d * d;
  }
  ++m.failing_cycles;
  m.pairs_trained += trained;
  return trained;
}
}  // namespace

std::vector<std::size_t> rank_views(const AgentModel& m, std::span<const TestView> views, bool with_change) {
  const std::size_t n = views.size();
  // The same comparator as agent_before, with each test's parts computed once (agent_ranking.h).
  if (m.config.ranking == RankingRule::comparator_sort) return rank_by_agent(m, views, with_change);

  // Summed preference against every other test (or a fixed, seeded sample of opponents in large cycles).
  std::vector<std::size_t> opponents;
  if (n <= m.config.preference_sum_cap) {
    opponents.resize(n);
    for (std::size_t i = 0; i < n; ++i) opponents[i] = i;
  } else {
    rl::Rng rng(rl::derive_seed(rl::derive_seed(m.config.seed, kOpponentSamplingStream), n));
    opponents.resize(m.config.preference_sum_cap);
    for (auto& o : opponents) o = rng.below(n);
  }
  std::vector<double> score(n, 0.0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t o : opponents)
      if (o != i)
        if (auto p = preference(m, views[i], views[o])) score[i] += *p;
  return comparator_sort(n, [&](std::size_t a, std::size_t b) {
    const double d = score[a] - score[b];
    if (std::fabs(d) > kIndifferent) return d > 0;
    return agent_before(m, views[a], views[b], with_change);
  });
}

}  // namespace qprio::tcp
