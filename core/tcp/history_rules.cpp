#include "core/tcp/history_rules.h"

#include <algorithm>
#include <numeric>

#include "core/tcp/name_heads.h"
#include "core/tcp/prioritizer.h"

namespace qprio::tcp {

RuleKey RuleKey::of(const TestHistory* h, double expected_duration, std::string_view name,
                    FailureEvidence evidence) noexcept {
  RuleKey k;
  k.expected_duration = expected_duration;
  k.name = name;
  if (h != nullptr && h->known()) {
    const auto since = evidence == FailureEvidence::real_failures ? h->runs_since_fault() : h->runs_since_failure();
    if (since) k.runs_since_failure = *since;
  }
  return k;
}

bool latest_failure_before(const RuleKey& a, const RuleKey& b) noexcept {
  if (a.runs_since_failure != b.runs_since_failure) return a.runs_since_failure < b.runs_since_failure;
  if (a.expected_duration != b.expected_duration) return a.expected_duration < b.expected_duration;
  return a.name < b.name;
}

double smith_probability(const TestHistory* h, FailureEvidence evidence) noexcept {
  if (h == nullptr || !h->known()) return 0.5;
  return evidence == FailureEvidence::real_failures ? h->fault_rate(0.5, 1.0) : h->failure_rate(0.5, 1.0);
}

double smith_score(double probability, double expected_duration, double eps) noexcept {
  return probability / (expected_duration + eps);
}

double smith_eps(double median_expected_duration) noexcept {
  return std::max(kSmithEpsFraction * median_expected_duration, 1e-9);
}

namespace {
std::vector<std::size_t> identity(std::size_t n) {
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  return order;
}
struct HistoryKey {
  bool last_failed = false;
  std::uint32_t recent_failures = 0;
  double duration = 0.0;  // Prioritizer::expected_duration, the one duration key of every rule
};

std::vector<HistoryKey> keys_of(std::span<const std::string> tests, const Prioritizer& p) {
  std::vector<HistoryKey> keys;
  keys.reserve(tests.size());
  for (const std::string& t : tests) {
    const TestHistory* h = p.history(t);
    if (h == nullptr || !h->known()) {
      keys.push_back({});  // no duration is invented for a test never seen
    } else {
      keys.push_back(HistoryKey{h->last_failed(), h->failures_in_last(10), p.expected_duration(t)});
    }
  }
  return keys;
}

}  // namespace

std::vector<std::size_t> latest_failure_order(std::span<const std::string> tests, const Prioritizer& p) {
  return latest_failure_order(tests, p.histories_of(tests), p);
}

namespace {

template <class Name>
std::vector<std::size_t> latest_failure_order_of(std::span<const Name> tests,
                                                 std::span<const TestHistory* const> histories, const Prioritizer& p) {
  // latest_failure_before on flat keys (the name's head before the name, NameHeads), ties in index order:
  // the stable sort's order, for a cycle of 100,000 tests without reading names on most comparisons.
  struct Keyed {
    std::uint32_t runs_since_failure;
    double expected_duration;
    std::uint64_t head;
    std::size_t index;
  };
  const NameHeads heads = NameHeads::of(tests.size(), [&](std::size_t i) { return std::string_view(tests[i]); });
  std::vector<Keyed> keyed;
  keyed.reserve(tests.size());
  for (std::size_t i = 0; i < tests.size(); ++i) {
    const RuleKey k = RuleKey::of(histories[i], p.expected_duration(histories[i]), tests[i]);
    keyed.push_back({k.runs_since_failure, k.expected_duration, heads.head(tests[i]), i});
  }
  std::sort(keyed.begin(), keyed.end(), [&](const Keyed& x, const Keyed& y) {
    if (x.runs_since_failure != y.runs_since_failure) return x.runs_since_failure < y.runs_since_failure;
    if (x.expected_duration != y.expected_duration) return x.expected_duration < y.expected_duration;
    if (x.head != y.head) return x.head < y.head;
    if (const int c = std::string_view(tests[x.index]).compare(tests[y.index])) return c < 0;
    return x.index < y.index;
  });
  std::vector<std::size_t> order;
  order.reserve(tests.size());
  for (const Keyed& k : keyed) order.push_back(k.index);
  return order;
}

}  // namespace

std::vector<std::size_t> latest_failure_order(std::span<const std::string> tests,
                                              std::span<const TestHistory* const> histories, const Prioritizer& p) {
  return latest_failure_order_of(tests, histories, p);
}

std::vector<std::size_t> latest_failure_order(std::span<const std::string_view> tests,
                                              std::span<const TestHistory* const> histories, const Prioritizer& p) {
  return latest_failure_order_of(tests, histories, p);
}

std::vector<std::size_t> smith_rule_order(std::span<const std::string> tests, const Prioritizer& p) {
  const double eps = smith_eps(p.median_expected_duration());
  std::vector<double> score;
  score.reserve(tests.size());
  for (const std::string& t : tests)
    score.push_back(smith_score(smith_probability(p.history(t)), p.expected_duration(t), eps));
  std::vector<std::size_t> order = identity(tests.size());
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (score[a] != score[b]) return score[a] > score[b];
    return tests[a] < tests[b];
  });
  return order;
}

std::vector<std::size_t> last_failed_then_recent_failures_order(std::span<const std::string> tests,
                                                               const Prioritizer& p) {
  const std::vector<HistoryKey> keys = keys_of(tests, p);
  std::vector<std::size_t> order = identity(tests.size());
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const HistoryKey& x = keys[a];
    const HistoryKey& y = keys[b];
    if (x.last_failed != y.last_failed) return x.last_failed;
    if (x.recent_failures != y.recent_failures) return x.recent_failures > y.recent_failures;
    if (x.duration != y.duration) return x.duration < y.duration;
    return tests[a] < tests[b];
  });
  return order;
}

std::vector<std::size_t> shortest_first_order(std::span<const std::string> tests, const Prioritizer& p) {
  const std::vector<HistoryKey> keys = keys_of(tests, p);
  std::vector<std::size_t> order = identity(tests.size());
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (keys[a].duration != keys[b].duration) return keys[a].duration < keys[b].duration;
    return tests[a] < tests[b];
  });
  return order;
}

}  // namespace qprio::tcp
