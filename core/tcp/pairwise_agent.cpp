#include "core/tcp/pairwise_agent.h"

#include <algorithm>
#include <cmath>

#include "core/tcp/comparator_sort.h"
#include "core/tcp/pair_sampler.h"

namespace qprio::tcp {

namespace {

constexpr double kIndifferent = 1e-9;

// Index of the state within the table that learns the given reward part.
struct TableStates {
  std::uint32_t failure;  // joint state when tables are not split
  std::uint32_t duration;
};

TableStates table_states(const Model& m, const PairStates& s) noexcept {
  if (m.config.split_tables) return {s.failure, s.duration};
  return {static_cast<std::uint32_t>(s.failure * duration_states() + s.duration), 0};
}

TableStates mirrored(const Model& m, const PairStates& s) noexcept {
  return table_states(m, PairStates{mirror_failure(s.failure), mirror_duration(s.duration)});
}

bool trusted(const Model& m, const std::vector<std::uint32_t>& visits, std::uint32_t s) noexcept {
  return static_cast<std::uint64_t>(visits[2 * s]) + visits[2 * s + 1] >= m.config.min_visits;
}

double step(const Model& m, std::uint32_t visits) noexcept {
  if (m.config.step_rule == StepRule::constant) return m.config.alpha;
  return std::max(1.0 / visits, m.config.alpha_floor);
}

void bellman(const Model& m, rl::QTable& q, std::vector<std::uint32_t>& visits, std::uint32_t s, std::size_t a,
             double target) noexcept {
  auto& n = visits[2 * s + a];
  if (n < 0xffffffffu) ++n;
  double& v = q.at(s, a);
  v += step(m, n) * (target - v);
}

}  // namespace

Reward reward(const Outcome& first, const Outcome& second, double tie_reward) noexcept {
  Reward r;
  if (first.failed && !second.failed) r.failure = 1.0;
  if (first.failed == second.failed && first.duration <= second.duration) r.duration = tie_reward;
  return r;
}

std::optional<double> preference(const Model& m, const TestView& a, const TestView& b) noexcept {
  const TableStates s = table_states(m, encode(a, b));
  bool any = false;
  double p = 0.0;
  if (trusted(m, m.failure_visits, s.failure)) {
    p += m.failure.at(s.failure, 1) - m.failure.at(s.failure, 0);
    any = true;
  }
  if (m.config.split_tables && trusted(m, m.duration_visits, s.duration)) {
    p += m.duration.at(s.duration, 1) - m.duration.at(s.duration, 0);
    any = true;
  }
  if (!any) return std::nullopt;
  return p;
}

bool heuristic_before(const TestView& a, const TestView& b) noexcept {
  if (a.last_failed != b.last_failed) return a.last_failed;
  if (a.failures_last10 != b.failures_last10) return a.failures_last10 > b.failures_last10;
  return a.duration < b.duration;
}

bool agent_before(const Model& m, const TestView& a, const TestView& b) noexcept {
  if (auto p = preference(m, a, b); p && std::fabs(*p) > kIndifferent) return *p > 0;
  return heuristic_before(a, b);
}

std::size_t train_on_cycle(Model& m, std::span<const TestView> views, std::span<const Outcome> outcomes,
                           std::uint64_t cycle_index) {
  const AgentConfig& c = m.config;
  std::uint64_t mix = c.seed ^ (cycle_index * 0x9e3779b97f4a7c15ULL);
  rl::Rng rng(rl::Rng::splitmix64(mix));
  std::vector<std::uint8_t> failed(outcomes.size());
  for (std::size_t i = 0; i < outcomes.size(); ++i) failed[i] = outcomes[i].failed ? 1 : 0;
  std::vector<TestPair> pairs;
  sample_pairs(failed, c.max_pairs, c.partners_per_failure, rng, pairs);
  if (pairs.empty()) return 0;

  std::vector<PairStates> states(pairs.size());
  std::size_t trained = 0;
  for (std::uint32_t episode = 0; episode < c.episodes; ++episode) {
    for (std::size_t k = pairs.size(); k > 1; --k) std::swap(pairs[k - 1], pairs[rng.below(k)]);
    for (std::size_t k = 0; k < pairs.size(); ++k) states[k] = encode(views[pairs[k].first], views[pairs[k].second]);
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      const auto [i, j] = pairs[k];
      const TableStates s = table_states(m, states[k]);
      const TableStates ms = mirrored(m, states[k]);
      // Action 1 puts i first, action 0 puts j first.
      const Reward rewards[2] = {reward(outcomes[j], outcomes[i], c.tie_reward),
                                 reward(outcomes[i], outcomes[j], c.tie_reward)};
      std::size_t action;
      if (rng.uniform() < c.epsilon) {
        action = rng.below(2);
      } else {
        double q1 = m.failure.at(s.failure, 1), q0 = m.failure.at(s.failure, 0);
        if (c.split_tables) {
          q1 += m.duration.at(s.duration, 1);
          q0 += m.duration.at(s.duration, 0);
        }
        action = q1 > q0 ? 1 : 0;
      }
      const bool last = k + 1 == pairs.size();
      std::optional<TableStates> next;
      if (!last && c.gamma > 0.0) next = table_states(m, states[k + 1]);
      const std::size_t actions[2] = {action, 1 - action};
      const std::size_t updates = c.update_both_actions ? 2 : 1;
      for (std::size_t u = 0; u < updates; ++u) {
        const std::size_t a = actions[u];
        const Reward& r = rewards[a];
        if (c.split_tables) {
          const double tf = r.failure + (next ? c.gamma * m.failure.max_value(next->failure) : 0.0);
          const double td = r.duration + (next ? c.gamma * m.duration.max_value(next->duration) : 0.0);
          bellman(m, m.failure, m.failure_visits, s.failure, a, tf);
          bellman(m, m.failure, m.failure_visits, ms.failure, 1 - a, tf);
          bellman(m, m.duration, m.duration_visits, s.duration, a, td);
          bellman(m, m.duration, m.duration_visits, ms.duration, 1 - a, td);
        } else {
          const double t = r.total() + (next ? c.gamma * m.failure.max_value(next->failure) : 0.0);
          bellman(m, m.failure, m.failure_visits, s.failure, a, t);
          bellman(m, m.failure, m.failure_visits, ms.failure, 1 - a, t);
        }
      }
      ++trained;
    }
  }
  m.pairs_trained += trained;
  return trained;
}

std::vector<std::size_t> rank_views(const Model& m, std::span<const TestView> views) {
  const std::size_t n = views.size();
  if (m.config.ranking == RankingRule::comparator_sort)
    return comparator_sort(n, [&](std::size_t a, std::size_t b) { return agent_before(m, views[a], views[b]); });

  // Summed preference against every other test (or a fixed, seeded sample of opponents in large cycles).
  std::vector<std::size_t> opponents;
  if (n <= m.config.preference_sum_cap) {
    opponents.resize(n);
    for (std::size_t i = 0; i < n; ++i) opponents[i] = i;
  } else {
    std::uint64_t mix = m.config.seed ^ (n * 0xd1b54a32d192ed03ULL);
    rl::Rng rng(rl::Rng::splitmix64(mix));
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
    if (std::fabs(d) > kIndifferent * static_cast<double>(opponents.size())) return d > 0;
    return agent_before(m, views[a], views[b]);
  });
}

}  // namespace qprio::tcp
