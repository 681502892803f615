#include "core/tcp/prior_orders.h"

#include <algorithm>
#include <bit>

#include "core/tcp/name_heads.h"

namespace qprio::tcp {

namespace {

// A double as an unsigned integer of the same order: -0 as +0 (compare_prior finds them equal); no NaN
// reaches a prior key (scores, durations and evidence are finite).
std::uint64_t ordered_bits(double x) noexcept {
  const auto bits = std::bit_cast<std::uint64_t>(x + 0.0);
  return (bits >> 63) != 0 ? ~bits : bits | (std::uint64_t{1} << 63);
}

// compare_prior's key as integers compared in turn (a "higher first" field complemented), so the sort's
// comparisons are integer compares whatever the rule; the names decide where every word ties, as there.
struct Keyed {
  std::uint64_t first;
  std::uint64_t second;
  std::uint64_t third;
  std::uint64_t fourth;
  std::uint64_t head;
  std::uint32_t index;
  std::uint8_t tier;
};

Keyed keyed_of(const PriorRule& rule, const PriorKey& k, std::uint32_t index) noexcept {
  const std::uint64_t first = ordered_bits(k.first);
  return Keyed{rule.higher_first() ? ~first : first, ordered_bits(k.second), ordered_bits(k.third),
               ordered_bits(k.fourth), k.head, index, k.tier};
}

}  // namespace

PriorOrder prior_order(const AgentConfig& config, const PriorRule& rule, std::span<const TestView> views) {
  const std::size_t n = views.size();
  const NameHeads heads = NameHeads::of(n, [&](std::size_t i) { return views[i].rule.name; });
  std::vector<Keyed> keyed(n);
  for (std::uint32_t i = 0; i < n; ++i)
    keyed[i] = keyed_of(rule, prior_key(config, rule, views[i], heads.head(views[i].rule.name)), i);
  // Three-way on the words, then the names.
  const auto compare = [&](const Keyed& x, const Keyed& y) {
    if (x.tier != y.tier) return x.tier < y.tier ? -1 : 1;
    if (x.first != y.first) return x.first < y.first ? -1 : 1;
    if (x.second != y.second) return x.second < y.second ? -1 : 1;
    if (x.third != y.third) return x.third < y.third ? -1 : 1;
    if (x.fourth != y.fourth) return x.fourth < y.fourth ? -1 : 1;
    if (x.head != y.head) return x.head < y.head ? -1 : 1;
    return views[x.index].rule.name.compare(views[y.index].rule.name);
  };
  std::sort(keyed.begin(), keyed.end(), [&](const Keyed& x, const Keyed& y) {
    const int c = compare(x, y);
    return c != 0 ? c < 0 : x.index < y.index;
  });
  PriorOrder sorted{std::vector<std::uint32_t>(n), std::vector<std::uint32_t>(n), true};
  std::uint32_t at = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (k > 0 && compare(keyed[k - 1], keyed[k]) != 0) ++at;
    sorted.order[k] = keyed[k].index;
    sorted.positions[keyed[k].index] = at;
  }
  sorted.distinct = n == 0 || at + 1 == n;
  return sorted;
}

PriorOrder regrouped_prior_order(const PriorRule& rule, const PriorOrder& history, std::span<const TestView> views) {
  // prior_key: own_file_first is (tier, the history key) and own_then_evidence (tier, evidence higher
  // first, the history key: for Smith's rule -calibrated lower first is calibrated higher first), so the
  // history order with its tie groups already holds every comparison past the first words.
  struct Regrouped {
    std::uint64_t tier_and_group;  // tier above the history tie group
    std::uint64_t evidence;
    std::uint32_t at;  // position in the history order: ties keep it, as a sort ties by index there
    std::uint32_t index;
  };
  const std::size_t n = views.size();
  std::vector<Regrouped> keyed(n);
  for (std::uint32_t at = 0; at < n; ++at) {
    const std::uint32_t i = history.order[at];
    const TestView& v = views[i];
    const std::uint64_t tier = (v.change_level & kOwnLevel) ? 0 : 1;
    const std::uint64_t evidence = rule.prior == ChangePrior::own_then_evidence ? ~ordered_bits(v.change_evidence) : 0;
    keyed[at] = Regrouped{tier << 32 | history.positions[i], evidence, at, i};
  }
  const auto words_before = [](const Regrouped& x, const Regrouped& y) {
    if ((x.tier_and_group >> 32) != (y.tier_and_group >> 32)) return x.tier_and_group < y.tier_and_group;
    return x.evidence < y.evidence;
  };
  std::sort(keyed.begin(), keyed.end(), [&](const Regrouped& x, const Regrouped& y) {
    if (words_before(x, y)) return true;
    if (words_before(y, x)) return false;
    return x.at < y.at;
  });
  PriorOrder sorted{std::vector<std::uint32_t>(n), std::vector<std::uint32_t>(n), true};
  std::uint32_t group = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (k > 0 && (keyed[k - 1].tier_and_group != keyed[k].tier_and_group || keyed[k - 1].evidence != keyed[k].evidence))
      ++group;
    sorted.order[k] = keyed[k].index;
    sorted.positions[keyed[k].index] = group;
  }
  sorted.distinct = n == 0 || group + 1 == n;
  return sorted;
}

void PriorOrders::bind(const AgentConfig& config, std::vector<TestView> views) {
  config_ = config;
  views_ = std::move(views);
  sorted_.fill(false);
}

bool PriorOrders::bound_to(const AgentConfig& config, std::span<const TestView> views) const noexcept {
  return config == config_ && std::equal(views.begin(), views.end(), views_.begin(), views_.end());
}

const PriorOrder& PriorOrders::order(const PriorRule& rule) {
  const std::size_t at = slot(rule);
  if (!sorted_[at]) {
    if (rule.prior == ChangePrior::own_file_first || rule.prior == ChangePrior::own_then_evidence) {
      const PriorOrder& history = order(PriorRule{ChangePrior::history, rule.smith});
      orders_[at] = regrouped_prior_order(rule, history, views_);
    } else {
      orders_[at] = prior_order(config_, rule, views_);
    }
    sorted_[at] = true;
  }
  return orders_[at];
}

}  // namespace qprio::tcp
