#include "core/tcp/pair_state.h"

#include <cmath>

namespace qprio::tcp {

namespace {

// Components are signed buckets in [-k, k] (mirroring negates them) plus the pair of new-test flags
// (mirroring swaps them); mixed radix with the flags as the lowest digit.
constexpr int kOddsRadius = 10;       // failure log-odds difference: 21 buckets of 0.25
constexpr double kOddsWidth = 0.25;
constexpr int kDurationRadius = 12;   // log duration ratio: 25 buckets of 0.25 (about 28% per step)
constexpr double kDurationWidth = 0.25;
// Lifetime log-odds difference: only a large gap (>= 1 on the log-odds scale) counts, as a sign. It keeps
// a test that failed once recently from passing for one that fails half the time.
constexpr int kLifeRadius = 1;
constexpr double kLifeWidth = 2.0;
constexpr std::uint32_t kFailureRadices[] = {4, 2 * kOddsRadius + 1, 2 * kLifeRadius + 1};
constexpr std::uint32_t kDurationRadices[] = {4, 2 * kDurationRadius + 1};
// Weight, in runs, of the global failure rate in a test's smoothed rate: a test with two or three runs
// is not yet trusted to differ much from the project as a whole.
constexpr double kPriorWeight = 3.0;

int bucket(double diff, double width, int radius) {
  // Symmetric around zero, so bucket(-x) == -bucket(x): the mirror property rests on this.
  const double mag = std::fabs(diff) / width;
  int b = mag < 0.5 ? 0 : static_cast<int>(std::floor(mag + 0.5));
  if (b > radius) b = radius;
  return diff < 0 ? -b : b;
}

std::uint32_t flags(const TestView& a, const TestView& b) { return (a.is_new ? 2u : 0u) | (b.is_new ? 1u : 0u); }
std::uint32_t swap_flags(std::uint32_t f) { return ((f & 1u) << 1) | ((f >> 1) & 1u); }

template <std::size_t N>
std::uint32_t pack(const std::uint32_t (&radices)[N], const std::uint32_t (&digits)[N]) {
  std::uint32_t s = 0;
  for (std::size_t i = N; i-- > 0;) s = s * radices[i] + digits[i];
  return s;
}
template <std::size_t N>
std::uint32_t mirror(const std::uint32_t (&radices)[N], std::uint32_t s) {
  std::uint32_t d[N];
  for (std::size_t i = 0; i < N; ++i) {
    d[i] = s % radices[i];
    s /= radices[i];
  }
  d[0] = swap_flags(d[0]);
  for (std::size_t i = 1; i < N; ++i) d[i] = radices[i] - 1 - d[i];  // offset digit: v + k -> -v + k
  return pack(radices, d);
}
template <std::size_t N>
std::size_t product(const std::uint32_t (&radices)[N]) {
  std::size_t p = 1;
  for (auto r : radices) p *= r;
  return p;
}

}  // namespace

TestView TestView::of(const TestHistory* h, double prior, double cold_duration) noexcept {
  TestView v;
  if (h == nullptr || !h->known()) {
    v.duration = cold_duration;
    v.failure_log_odds = std::log(prior / (1.0 - prior));
    v.lifetime_log_odds = v.failure_log_odds;
    return v;
  }
  v.is_new = false;
  v.last_failed = h->last_failed();
  v.failures_last10 = static_cast<std::uint8_t>(h->failures_in_last(10));
  const double p = h->failure_rate(prior, kPriorWeight);
  v.failure_log_odds = std::log(p / (1.0 - p));
  const double life = (h->failures + prior * kPriorWeight) / (h->runs + kPriorWeight);
  v.lifetime_log_odds = std::log(life / (1.0 - life));
  v.duration = h->median_recent_duration();
  return v;
}

std::size_t failure_states() noexcept { return product(kFailureRadices); }
std::size_t duration_states() noexcept { return product(kDurationRadices); }

PairStates encode(const TestView& a, const TestView& b) noexcept {
  const std::uint32_t f = flags(a, b);
  // A new test has no failure history of its own: against a known test it is its own bucket, so what the
  // agent learns there is how new tests fare, not noise from the prior it was smoothed toward.
  const int odds = a.is_new != b.is_new ? 0 : bucket(a.failure_log_odds - b.failure_log_odds, kOddsWidth, kOddsRadius);
  const int life = a.is_new != b.is_new ? 0 : bucket(a.lifetime_log_odds - b.lifetime_log_odds, kLifeWidth, kLifeRadius);
  const std::uint32_t fd[] = {f, static_cast<std::uint32_t>(odds + kOddsRadius),
                              static_cast<std::uint32_t>(life + kLifeRadius)};
  const double ratio = std::log((a.duration + 1e-3) / (b.duration + 1e-3));
  const int dur = bucket(ratio, kDurationWidth, kDurationRadius);
  const std::uint32_t dd[] = {f, static_cast<std::uint32_t>(dur + kDurationRadius)};
  return {pack(kFailureRadices, fd), pack(kDurationRadices, dd)};
}

std::uint32_t mirror_failure(std::uint32_t s) noexcept { return mirror(kFailureRadices, s); }
std::uint32_t mirror_duration(std::uint32_t s) noexcept { return mirror(kDurationRadices, s); }

}  // namespace qprio::tcp
