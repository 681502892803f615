#include "core/tcp/agent_ranking.h"

#include <algorithm>
#include <optional>

#include "core/tcp/comparator_sort.h"
#include "core/tcp/name_heads.h"
#include "core/tcp/pairwise_agent.h"
#include "core/tcp/prior_orders.h"

namespace qprio::tcp {

AgentComparator::AgentComparator(const AgentModel& model, std::span<const TestView> views, bool with_change,
                                 RankObjective objective)
    : model_(model), rule_(prior_rule(model, with_change, objective)), decisions_(model.states.states(), kUnseen) {
  const NameHeads heads = NameHeads::of(views.size(), [&](std::size_t i) { return views[i].rule.name; });
  keys_.reserve(views.size());
  for (const TestView& v : views)
    keys_.push_back(Key{category(v), v.log_duration, v.log_smith, v.change_level,
                        prior_key(model.config, rule_, v, heads.head(v.rule.name)), v.rule.name});
}

AgentComparator::Decision AgentComparator::decision(std::uint32_t state) {
  Decision& d = decisions_[state];
  if (d == kUnseen) {
    const auto p = state_preference(model_, state);
    d = !p ? kNoEvidence : (*p > 0 ? kFirstFirst : kSecondFirst);
  }
  return d;
}

bool AgentComparator::operator()(std::size_t a, std::size_t b) {
  const Key& x = keys_[a];
  const Key& y = keys_[b];
  // agent_before: the learned preference where the state has evidence ...
  const Decision d = decision(encode(x.category, y.category, x.log_duration - y.log_duration, x.log_smith - y.log_smith,
                                     change_bucket(x.change_level, y.change_level)));
  if (d != kNoEvidence) return d == kFirstFirst;
  // ... else the prior (agent_prior.h).
  return compare_prior(rule_, x.prior, x.name, y.prior, y.name) < 0;
}

namespace {

// What one comparison of the merge reads, moved with the test through the merge (sequential reads).
struct MergeKey {
  double log_duration = 0.0;
  double log_smith = 0.0;
  std::uint32_t prior = 0;  // position in the prior's order; equal only where the prior ties
  std::uint32_t index_category = 0;  // index << kCategoryBits | category
};
constexpr unsigned kCategoryBits = 6;
constexpr std::uint32_t kCategoryMask = (1u << kCategoryBits) - 1;
constexpr std::size_t kMaxKeyed = std::size_t{1} << (32 - kCategoryBits);

}  // namespace

namespace {

// 1. The prior alone is a strict weak order: sorted once (prior_order, or taken from a PriorOrders that
// has it), each test's position in it replaces the comparator's fallback chain (score or recency, duration,
// name) by one integer compare. Ties end in the index, so where no pair state has evidence this order is
// already the merge sort's answer.
class SortedPrior {
 public:
  SortedPrior(const AgentModel& model, std::span<const TestView> views, const PriorRule& rule,
              PriorOrders* orders = nullptr)
      : sorted_(orders != nullptr ? &orders->order(rule) : &own_) {
    if (orders == nullptr) own_ = prior_order(model.config, rule, views);
  }
  SortedPrior(const SortedPrior&) = delete;  // sorted_ may point at own_
  SortedPrior& operator=(const SortedPrior&) = delete;
  // The tests in the prior's order.
  std::vector<std::size_t> order() const { return std::vector<std::size_t>(sorted_->order.begin(), sorted_->order.end()); }
  // Each test's position in the prior's order, equal tests sharing one.
  const std::vector<std::uint32_t>& positions() const { return sorted_->positions; }

 private:
  PriorOrder own_;
  const PriorOrder* sorted_;
};

// 2. The learned decisions, from the states on the table's allocated pages (every other state has no
// evidence), and which category pairs have any. The model keeps them (AgentModel::decisions) unless its
// table was written by hand since.
struct LearnedDecisions {
  std::vector<std::int8_t> scanned;  // when the model's own are stale
  std::span<const std::int8_t> by_state;
  std::vector<std::uint8_t> pair_learned = std::vector<std::uint8_t>(std::size_t{1} << (2 * kCategoryBits), 0);
  bool any = false;

  explicit LearnedDecisions(const AgentModel& model) {
    const std::size_t cats = categories();
    const auto mark = [&](std::size_t pair) {
      pair_learned[(pair / cats) << kCategoryBits | (pair % cats)] = 1;
      any = true;
    };
    if (model.decisions_current()) {
      const auto& by_pair = model.decisions.by_category_pair;
      for (std::size_t pair = 0; pair < by_pair.size(); ++pair)
        if (by_pair[pair] > 0) mark(pair);
      by_state = model.decisions.by_state;
      return;
    }
    scanned.assign(model.states.states(), 0);
    model.states.for_each_stored([&](std::size_t s, const rl::StateValues&) {
      const auto p = state_preference(model, static_cast<std::uint32_t>(s));
      if (!p) return;
      scanned[s] = *p > 0 ? 1 : -1;
      mark(category_pair(static_cast<std::uint32_t>(s)));
    });
    by_state = scanned;
  }
  LearnedDecisions(const LearnedDecisions&) = delete;
  LearnedDecisions& operator=(const LearnedDecisions&) = delete;
};

// The change levels by test, read only where a category pair has learned states and the ranking has a
// change at all (empty otherwise), so a ranking without one reads nothing more than before changes existed.
std::vector<std::uint8_t> change_levels(std::span<const TestView> views) {
  std::vector<std::uint8_t> levels;
  const bool any = std::any_of(views.begin(), views.end(), [](const TestView& v) { return v.change_level != 0; });
  if (!any) return levels;
  levels.resize(views.size());
  for (std::size_t j = 0; j < views.size(); ++j) levels[j] = views[j].change_level;
  return levels;
}

}  // namespace

std::vector<std::size_t> rank_by_agent(const AgentModel& model, std::span<const TestView> views, bool with_change,
                                       RankObjective objective) {
  const std::size_t n = views.size();
  static_assert(kCategoryMask >= 1);
  if (n >= kMaxKeyed || categories() > kCategoryMask + 1) {
    AgentComparator before(model, views, with_change, objective);
    return comparator_sort(n, before);
  }
  const SortedPrior prior(model, views, prior_rule(model, with_change, objective));
  const LearnedDecisions learned(model);
  if (!learned.any) return prior.order();

  const std::vector<std::uint8_t> levels = change_levels(views);
  const bool changes = !levels.empty();
  std::vector<MergeKey> keys(n);
  {
    const std::vector<std::uint32_t>& position = prior.positions();
    for (std::size_t i = 0; i < n; ++i)
      keys[i] = MergeKey{views[i].log_duration, views[i].log_smith, position[i],
                         static_cast<std::uint32_t>(i) << kCategoryBits | category(views[i])};
  }
  // 3. agent_before on the keys: the learned preference where the state has evidence, else the prior.
  const std::span<const std::int8_t> decisions = learned.by_state;
  comparator_sort_items(keys, [&](const MergeKey& x, const MergeKey& y) {
    const std::uint32_t cx = x.index_category & kCategoryMask, cy = y.index_category & kCategoryMask;
    if (learned.pair_learned[cx << kCategoryBits | cy]) {
      const int bucket = changes ? change_bucket(levels[x.index_category >> kCategoryBits], levels[y.index_category >> kCategoryBits]) : 0;
      const std::int8_t d =
          decisions[encode(cx, cy, x.log_duration - y.log_duration, x.log_smith - y.log_smith, bucket)];
      if (d != 0) return d > 0;
    }
    return x.prior < y.prior;
  });
  std::vector<std::size_t> order(n);
  for (std::size_t k = 0; k < n; ++k) order[k] = keys[k].index_category >> kCategoryBits;
  return order;
}

namespace {

// Whether the order without the change sorts its prior as the one with it does (agent_prior.h): the
// history prior, or own_file_first with every test in one tier.
bool plain_prior_is_the_same(const PriorRule& with, std::span<const TestView> views) {
  if (with.prior == ChangePrior::history) return true;
  return with.prior == ChangePrior::own_file_first &&
         std::none_of(views.begin(), views.end(), [](const TestView& v) { return (v.change_level & kOwnLevel) != 0; });
}

// A MergeKey with the test's position in the prior of the order without the change beside it.
struct DualMergeKey {
  double log_duration = 0.0;
  double log_smith = 0.0;
  std::uint32_t prior = 0;
  std::uint32_t plain_prior = 0;
  std::uint32_t index_category = 0;
};

// The views as the order without the change reads them.
std::vector<TestView> without_change(std::span<const TestView> views) {
  std::vector<TestView> plain(views.begin(), views.end());
  for (TestView& v : plain) {
    v.change_level = 0;
    v.change_score = 0.0;
    v.change_evidence = 0.0;
  }
  return plain;
}

}  // namespace

ChangeRanking rank_by_agent_with_change(const AgentModel& model, std::span<const TestView> views, PriorOrders* orders) {
  const std::size_t n = views.size();
  if (orders != nullptr && (orders->views().data() != views.data() || !(orders->config() == model.config))) {
    orders->bind(model.config, std::vector<TestView>(views.begin(), views.end()));
    views = orders->views();
  }
  if (n >= kMaxKeyed || categories() > kCategoryMask + 1) {
    ChangeRanking r{rank_by_agent(model, views, true), false};
    r.moved = r.order != rank_by_agent(model, without_change(views), false);
    return r;
  }
  const PriorRule rule = prior_rule(model, true);
  const SortedPrior prior(model, views, rule, orders);
  const bool shared = plain_prior_is_the_same(rule, views);
  std::optional<SortedPrior> own_plain;
  if (!shared) own_plain.emplace(model, views, prior_rule(model, false), orders);  // its keys read no change field
  const SortedPrior& plain = shared ? prior : *own_plain;
  const LearnedDecisions learned(model);
  if (!learned.any) {
    ChangeRanking r{prior.order(), false};
    r.moved = !shared && r.order != plain.order();
    return r;
  }
  const std::vector<std::uint8_t> levels = change_levels(views);
  const bool changes = !levels.empty();
  std::vector<DualMergeKey> keys(n);
  {
    const std::vector<std::uint32_t>& position = prior.positions();
    const std::vector<std::uint32_t>& plain_position = plain.positions();
    for (std::size_t i = 0; i < n; ++i)
      keys[i] = DualMergeKey{views[i].log_duration, views[i].log_smith, position[i], plain_position[i],
                             static_cast<std::uint32_t>(i) << kCategoryBits | category(views[i])};
  }
  // rank_by_agent's comparison with the change, and while no answer differed the one without it.
  const std::span<const std::int8_t> decisions = learned.by_state;
  bool moved = false;
  comparator_sort_items(keys, [&](const DualMergeKey& x, const DualMergeKey& y) {
    const std::uint32_t cx = x.index_category & kCategoryMask, cy = y.index_category & kCategoryMask;
    const bool pair_learned = learned.pair_learned[cx << kCategoryBits | cy] != 0;
    const double log_duration_diff = x.log_duration - y.log_duration, log_smith_diff = x.log_smith - y.log_smith;
    const int bucket = pair_learned && changes ? change_bucket(levels[x.index_category >> kCategoryBits],
                                                               levels[y.index_category >> kCategoryBits])
                                               : 0;
    const std::int8_t d = pair_learned ? decisions[encode(cx, cy, log_duration_diff, log_smith_diff, bucket)] : 0;
    const bool before = d != 0 ? d > 0 : x.prior < y.prior;
    if (!moved) {
      const std::int8_t plain_d =
          !pair_learned ? 0 : bucket == 0 ? d : decisions[encode(cx, cy, log_duration_diff, log_smith_diff, 0)];
      moved = (plain_d != 0 ? plain_d > 0 : x.plain_prior < y.plain_prior) != before;
    }
    return before;
  });
  ChangeRanking r{std::vector<std::size_t>(n), moved};
  for (std::size_t k = 0; k < n; ++k) r.order[k] = keys[k].index_category >> kCategoryBits;
  return r;
}

}  // namespace qprio::tcp
