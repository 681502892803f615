#include "core/tcp/pair_state.h"

#include <cmath>

#include "core/tcp/change_signals.h"

namespace qprio::tcp {

namespace {

// Recency buckets: failures come in streaks, so how many runs ago a test last failed is the strongest
// single predictor of its next verdict; the buckets are finest where the streaks live.
//   0 new, 1..6 runs since failure 1, 2, 3-4, 5-9, 10-29, >= 30, 7 known and never failed.
constexpr std::uint32_t kRecency = kRecencyBuckets;
// Failures among the last 10 runs: 0-1, 2-4, >= 5 (a one-off against a habit).
constexpr std::uint32_t kCount = 3;
constexpr std::uint32_t kFlaky = 2;
constexpr std::uint32_t kCategories = kRecency * kCount * kFlaky;
// Log duration ratio buckets: about equal (within x1.5), shorter/longer, much (more than x4).
constexpr int kDurRadius = 2;
constexpr double kDurNear = 0.4, kDurFar = 1.4;
// Smith's rule sign, only when the two scores differ by more than x1.5.
constexpr int kSmithRadius = 1;
constexpr double kSmithNear = 0.4;
constexpr std::uint32_t kDurBuckets = 2 * kDurRadius + 1, kSmithBuckets = 2 * kSmithRadius + 1;
constexpr std::uint32_t kHistoryStates = kCategories * kCategories * kDurBuckets * kSmithBuckets;
// Change buckets -3..3 as indices: 0 for 0, 2k-1 for +k, 2k for -k (so bucket 0 keeps the history index).
constexpr std::uint32_t kChangeBuckets = 2 * kChangeBucketRadius + 1;
constexpr std::uint8_t kOwnBit = kOwnLevel, kCoBits = kCoFailureLevels;
std::uint32_t change_index(int bucket) noexcept {
  return bucket == 0 ? 0u : static_cast<std::uint32_t>(bucket > 0 ? 2 * bucket - 1 : -2 * bucket);
}
std::uint32_t mirror_history(std::uint32_t s) noexcept;
// A test counts as flaky once it has had a chance to flip (>= 4 runs) and flipped in 30% of them, or when
// its retries ever disagreed within one cycle.
constexpr double kFlakyFlipRate = 0.3;

std::uint32_t count_bucket(const TestView& v) noexcept {
  if (v.failures_last10 <= 1) return 0;
  if (v.failures_last10 <= 4) return 1;
  return 2;
}

int signed_bucket(double x, double near, double far, int radius) noexcept {
  const double m = std::fabs(x);
  int b = m <= near ? 0 : (radius >= 2 && m > far ? 2 : 1);
  return x < 0 ? -b : b;
}

}  // namespace

std::uint32_t recency_bucket(const TestView& v) noexcept {
  if (v.is_new) return 0;
  const std::uint32_t r = v.rule.runs_since_failure;
  if (r == RuleKey::kNeverFailed) return 7;
  if (r <= 1) return 1;
  if (r == 2) return 2;
  if (r <= 4) return 3;
  if (r <= 9) return 4;
  if (r <= 29) return 5;
  return 6;
}

void TestView::finish() noexcept {
  const double e = eps > 0 ? eps : 1e-9;
  log_duration = std::log(rule.expected_duration + e);
  log_smith = smith > 0 ? std::log(smith) : -1e300;
}

TestView TestView::of(const TestHistory* h, double expected_duration, double eps, std::string_view name,
                      const FailurePrior& prior) noexcept {
  TestView v;
  // The agent reads real failures only: a flaky failure is learned, and ranked, as a pass.
  v.rule = RuleKey::of(h, expected_duration, name, FailureEvidence::real_failures);
  v.eps = eps;
  v.smith_p = smith_probability(h, FailureEvidence::real_failures);
  v.smith = smith_score(v.smith_p, expected_duration, eps);
  const bool known = h != nullptr && h->known();
  const double p = known ? h->fault_rate(prior.known, 1.0) : prior.first_run;
  v.calibrated = smith_score(p, expected_duration, eps);
  if (h != nullptr && h->known()) {
    v.is_new = false;
    v.failures_last10 = static_cast<std::uint8_t>(h->faults_in_last(10));
    v.flaky = (h->runs >= 4 && h->flip_rate() >= kFlakyFlipRate) || h->flaky_runs > 0;
  }
  v.finish();
  return v;
}

std::uint32_t category(const TestView& v) noexcept {
  return (recency_bucket(v) * kCount + count_bucket(v)) * kFlaky + (v.flaky ? 1u : 0u);
}
std::size_t categories() noexcept { return kCategories; }
std::size_t history_pair_states() noexcept { return kHistoryStates; }
std::size_t pair_states() noexcept { return std::size_t{kHistoryStates} * kChangeBuckets; }

int change_bucket(std::uint8_t level_a, std::uint8_t level_b) noexcept {
  if (level_a == level_b) return 0;
  const int sign = level_a > level_b ? 1 : -1;
  if ((level_a & kOwnBit) != (level_b & kOwnBit)) return 3 * sign;
  if ((level_a & kCoBits) != (level_b & kCoBits)) return 2 * sign;
  return sign;
}

std::uint32_t encode(const TestView& a, const TestView& b) noexcept {
  return encode(category(a), category(b), a.log_duration - b.log_duration, a.log_smith - b.log_smith,
                change_bucket(a.change_level, b.change_level));
}

std::uint32_t encode(std::uint32_t category_a, std::uint32_t category_b, double log_duration_diff,
                     double log_smith_diff, int change) noexcept {
  const int dur = signed_bucket(log_duration_diff, kDurNear, kDurFar, kDurRadius);
  const double sr = log_smith_diff;
  const int smith = signed_bucket(std::isfinite(sr) ? sr : 0.0, kSmithNear, kSmithNear, kSmithRadius);
  std::uint32_t s = category_a * kCategories + category_b;
  s = s * kDurBuckets + static_cast<std::uint32_t>(dur + kDurRadius);
  s = s * kSmithBuckets + static_cast<std::uint32_t>(smith + kSmithRadius);
  return change_index(change) * kHistoryStates + s;
}

std::uint32_t category_pair(std::uint32_t s) noexcept { return (s % kHistoryStates) / (kDurBuckets * kSmithBuckets); }

std::uint32_t mirror(std::uint32_t s) noexcept {
  // Change index 0 stays; 2k-1 (a stronger by k) and 2k (b stronger by k) swap.
  const std::uint32_t change = s / kHistoryStates;
  const std::uint32_t mirrored_change = change == 0 ? 0 : (change % 2 == 1 ? change + 1 : change - 1);
  return mirrored_change * kHistoryStates + mirror_history(s % kHistoryStates);
}

namespace {
std::uint32_t mirror_history(std::uint32_t s) noexcept {
  const std::uint32_t smith = s % kSmithBuckets;
  s /= kSmithBuckets;
  const std::uint32_t dur = s % kDurBuckets;
  s /= kDurBuckets;
  const std::uint32_t cb = s % kCategories, ca = s / kCategories;
  std::uint32_t m = cb * kCategories + ca;
  m = m * kDurBuckets + (kDurBuckets - 1 - dur);
  m = m * kSmithBuckets + (kSmithBuckets - 1 - smith);
  return m;
}
}  // namespace

}  // namespace qprio::tcp
