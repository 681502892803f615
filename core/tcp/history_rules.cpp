#include "core/tcp/history_rules.h"

#include <algorithm>
#include <numeric>

#include "core/tcp/prioritizer.h"

namespace qprio::tcp {

RuleKey RuleKey::of(const TestHistory* h, double expected_duration, std::string_view name) noexcept {
  RuleKey k;
  k.expected_duration = expected_duration;
  k.name = name;
  if (h != nullptr && h->known())
    if (auto rs = h->runs_since_failure()) k.runs_since_failure = *rs;
  return k;
}

bool latest_failure_before(const RuleKey& a, const RuleKey& b) noexcept {
  if (a.runs_since_failure != b.runs_since_failure) return a.runs_since_failure < b.runs_since_failure;
  if (a.expected_duration != b.expected_duration) return a.expected_duration < b.expected_duration;
  return a.name < b.name;
}

double smith_probability(const TestHistory* h) noexcept {
  if (h == nullptr || !h->known()) return 0.5;
  return (h->decayed_failures + 0.5) / (h->decayed_runs + 1.0);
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
  std::vector<RuleKey> keys;
  keys.reserve(tests.size());
  for (const std::string& t : tests) keys.push_back(RuleKey::of(p.history(t), p.expected_duration(t), t));
  std::vector<std::size_t> order = identity(tests.size());
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return latest_failure_before(keys[a], keys[b]); });
  return order;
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

std::vector<std::size_t> last_failure_first_order(std::span<const std::string> tests, const Prioritizer& p) {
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
