// The rule orders sorted on flat keys with name heads (latest_failure_order, the two rule orders
// train_on_cycle scores) must equal the sorts through the rules' own comparators they replaced, and NRPA
// (an unstable sort of the optimal order, tied tests sharing their ranks) must equal NRPA by its
// definition: checked on seeded random cycles with many ties, repeated names and names that share long
// prefixes.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <optional>
#include <string>
#include <vector>

#include "core/rl/rng.h"
#include "core/tcp/history_rules.h"
#include "core/tcp/metrics.h"
#include "core/tcp/pairwise_agent.h"
#include "core/tcp/prior_orders.h"
#include "core/tcp/prioritizer.h"
#include "tests/support/random_views.h"

namespace qprio::tcp {
namespace {

std::vector<std::string> random_names(rl::Rng& rng, std::size_t n) {
  const std::vector<std::string> prefixes = {"", "org.example.module", "p.abcdefgh"};
  const std::string& prefix = prefixes[rng.below(prefixes.size())];
  std::vector<std::string> names;
  for (std::size_t k = 0; k < n; ++k) {
    std::string name = prefix;
    const std::size_t len = rng.below(13);
    for (std::size_t c = 0; c < len; ++c) name += "ab\x01\xffz0."[rng.below(7)];
    names.push_back(std::move(name));
  }
  return names;
}

TestHistory random_history(rl::Rng& rng) {
  TestHistory h;
  const double durations[] = {0.0, 0.5, 2.0, 7.25};
  const std::size_t runs = rng.below(6);
  for (std::size_t r = 0; r < runs; ++r) {
    MergedResult m;
    m.verdict = rng.below(4) == 0 ? Verdict::failed : rng.below(8) == 0 ? Verdict::skipped : Verdict::passed;
    m.flaky = rng.below(6) == 0;
    m.attempts = 1;
    m.duration = durations[rng.below(4)];
    h.observe(m, r);
  }
  return h;
}

TEST(KeyedSorts, LatestFailureOrderEqualsTheStableSort) {
  rl::Rng rng(41);
  const Prioritizer p;
  for (int round = 0; round < 300; ++round) {
    const std::size_t n = rng.below(400);
    const std::vector<std::string> pool = random_names(rng, 1 + rng.below(300));
    std::vector<std::string> tests;
    std::vector<TestHistory> store;
    store.reserve(n);
    std::vector<const TestHistory*> histories;
    for (std::size_t i = 0; i < n; ++i) {
      tests.push_back(pool[rng.below(pool.size())]);
      store.push_back(random_history(rng));
      histories.push_back(rng.below(5) == 0 ? nullptr : &store.back());
    }
    std::vector<RuleKey> keys;
    for (std::size_t i = 0; i < n; ++i) keys.push_back(RuleKey::of(histories[i], p.expected_duration(histories[i]), tests[i]));
    std::vector<std::size_t> reference(n);
    std::iota(reference.begin(), reference.end(), std::size_t{0});
    std::stable_sort(reference.begin(), reference.end(),
                     [&](std::size_t a, std::size_t b) { return latest_failure_before(keys[a], keys[b]); });
    ASSERT_EQ(latest_failure_order(tests, histories, p), reference) << round;
  }
}

// The rule comparisons train_on_cycle adds to the model, computed with the comparators themselves: the
// APFDc of Smith's order minus latest_failure's, and the first-failure share of latest_failure's order
// minus Smith's.
struct RuleDiffs {
  double apfdc = 0.0;
  double first_failure = 0.0;
};
RuleDiffs reference_rule_diff(const AgentModel& m, const std::vector<TestView>& views,
                              const std::vector<RankedOutcome>& outcomes) {
  const auto ranked_by = [&](auto&& before) {
    std::vector<std::size_t> order(views.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return before(views[a], views[b]); });
    std::vector<RankedOutcome> ranked;
    for (std::size_t i : order) ranked.push_back(outcomes[i]);
    return ranked;
  };
  const auto smith = ranked_by(calibrated_before);
  const auto latest = ranked_by([&](const TestView& a, const TestView& b) { return prior_before(m.config, a, b); });
  return {apfdc(smith).value_or(0.0) - apfdc(latest).value_or(0.0),
          first_failure_share(latest).value_or(1.0) - first_failure_share(smith).value_or(1.0)};
}

TEST(KeyedSorts, RuleScoresOfTrainingEqualTheComparatorSorts) {
  rl::Rng rng(43);
  for (int round = 0; round < 200; ++round) {
    const std::size_t n = 2 + rng.below(500);
    // Distinct names, as in a merged cycle (std::sort's order of equal elements is not specified).
    std::vector<std::string> names = random_names(rng, 3 * n);
    std::sort(names.begin(), names.end());
    names.erase(std::unique(names.begin(), names.end()), names.end());
    if (names.size() < 2) continue;
    const std::size_t count = std::min(n, names.size());
    std::vector<TestView> views;
    std::vector<RankedOutcome> outcomes;
    std::vector<TestHistory> histories;
    histories.reserve(count);
    for (std::size_t i = 0; i < count; ++i) {
      histories.push_back(random_history(rng));
      const TestHistory* h = rng.below(4) == 0 ? nullptr : &histories.back();
      const double expected = h != nullptr && h->known() ? h->median_recent_duration() : 0.5 * static_cast<double>(rng.below(3));
      views.push_back(TestView::of(h, expected, 0.01, names[i], FailurePrior{0.1, 0.3}));
      outcomes.push_back({rng.below(6) == 0, 0.5 * static_cast<double>(rng.below(4))});
    }
    if (std::none_of(outcomes.begin(), outcomes.end(), [](const RankedOutcome& o) { return o.failed; }))
      outcomes[0].failed = true;
    AgentConfig config;
    config.recency_horizon = rng.below(2) == 0 ? config.recency_horizon : static_cast<std::uint32_t>(1 + rng.below(5));
    AgentModel m = AgentModel::fresh(config);
    const RuleDiffs want = reference_rule_diff(m, views, outcomes);
    // As a cycle with a change trains (the history prior's scores then come from scoring the change priors).
    AgentModel with_change = m;
    train_on_cycle(m, views, outcomes, static_cast<std::uint64_t>(round));
    ASSERT_EQ(m.rule_cycles, 1u);
    ASSERT_EQ(m.rule_diff_sum, want.apfdc) << round;
    ASSERT_EQ(m.first_failure_diff_sum, want.first_failure) << round;
    train_on_cycle(with_change, views, outcomes, static_cast<std::uint64_t>(round), true);
    ASSERT_EQ(with_change.rule_diff_sum, want.apfdc) << round;
    ASSERT_EQ(with_change.first_failure_diff_sum, want.first_failure) << round;
  }
}

// NRPA by its definition (docs/replay.md, "Metrics"), with no sort: a test's optimal rank is n minus its
// 0-based position in the optimal order (failing first, then shorter first), and tests with the same verdict
// and duration, which the optimal order may hold in any order, share the mean of their positions' ranks.
// RPA = sum over the scored order of rank*(s_k)·(n−k), and the normaliser is the optimal order's RPA: each
// tie group's shared rank times the ranks of its positions, which sum to the shared rank times the group's
// size, so it is the sum of every rank* squared.
std::optional<double> reference_nrpa(const std::vector<RankedOutcome>& ranked) {
  const std::size_t n = ranked.size();
  if (n == 0) return std::nullopt;
  const auto optimal_first = [](const RankedOutcome& a, const RankedOutcome& b) {
    if (a.failed != b.failed) return a.failed;
    return a.duration < b.duration;
  };
  const auto nd = static_cast<double>(n);
  double rpa = 0.0, normaliser = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    std::size_t ahead = 0, tied = 0;  // tests the optimal order puts before it, and its tie group's size
    for (const RankedOutcome& other : ranked) {
      if (optimal_first(other, ranked[k]))
        ++ahead;
      else if (!optimal_first(ranked[k], other))
        ++tied;
    }
    // Positions ahead .. ahead + tied - 1 hold the group: the mean of their ranks n − p.
    const double rank_star = nd - static_cast<double>(ahead) - static_cast<double>(tied - 1) / 2.0;
    rpa += rank_star * (nd - static_cast<double>(k));
    normaliser += rank_star * rank_star;
  }
  return rpa / normaliser;
}

TEST(KeyedSorts, NrpaEqualsItsDefinition) {
  rl::Rng rng(47);
  for (int round = 0; round < 500; ++round) {
    std::vector<RankedOutcome> ranked(rng.below(300));
    for (auto& o : ranked) o = {rng.below(5) == 0, 0.25 * static_cast<double>(rng.below(6))};
    const auto got = nrpa(ranked), want = reference_nrpa(ranked);
    ASSERT_EQ(got.has_value(), want.has_value());
    if (got) {
      ASSERT_EQ(*got, *want) << round;
    }
  }
}

// own_file_first and own_then_evidence are regrouped from the history prior's order (PriorOrders): the
// order, the tie groups and `distinct` must be those prior_order sorts on their whole keys, for both
// history rules, with many ties on the change key, the history key and the names.
TEST(KeyedSorts, RegroupedChangePriorsEqualTheSortOfTheirWholeKeys) {
  rl::Rng rng(41);
  const AgentConfig config;
  for (int round = 0; round < 300; ++round) {
    const std::vector<std::string> names = random_names(rng, 1 + rng.below(8));
    const std::vector<TestView> views = testing::random_views(rng, rng.below(40), names, true);
    for (const bool smith : {false, true}) {
      PriorOrders orders;
      orders.bind(config, views);
      for (const ChangePrior prior : {ChangePrior::own_file_first, ChangePrior::own_then_evidence}) {
        const PriorRule rule{prior, smith};
        const PriorOrder want = prior_order(config, rule, views);
        const PriorOrder& got = orders.order(rule);
        ASSERT_EQ(got.order, want.order) << "round " << round << " prior " << static_cast<int>(prior) << " smith " << smith;
        ASSERT_EQ(got.positions, want.positions) << "round " << round;
        ASSERT_EQ(got.distinct, want.distinct) << "round " << round;
      }
    }
  }
}

}  // namespace
}  // namespace qprio::tcp
