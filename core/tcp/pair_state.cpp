#include "core/tcp/pair_state.h"

#include <cmath>

namespace qprio::tcp {

namespace {

// Components are signed values in [-k, k] (mirroring negates them) plus the pair of new-test flags
// (mirroring swaps them). Mixed radix with the flags as the lowest digit.
constexpr int kOddsRadius = 3;     // log-odds difference buckets: 7
constexpr int kDurationRadius = 4;  // log duration ratio buckets: 9
constexpr std::uint32_t kFailureRadices[] = {4, 3, 2 * kOddsRadius + 1, 3};  // flags, f3 sign, odds, recency
constexpr std::uint32_t kDurationRadices[] = {4, 2 * kDurationRadius + 1};   // flags, log ratio

int sign(long v) { return (v > 0) - (v < 0); }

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
void unpack(const std::uint32_t (&radices)[N], std::uint32_t s, std::uint32_t (&digits)[N]) {
  for (std::size_t i = 0; i < N; ++i) {
    digits[i] = s % radices[i];
    s /= radices[i];
  }
}
template <std::size_t N>
std::uint32_t mirror(const std::uint32_t (&radices)[N], std::uint32_t s) {
  std::uint32_t d[N];
  unpack(radices, s, d);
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
    return v;
  }
  v.is_new = false;
  v.last_failed = h->last_failed();
  v.failures_last3 = static_cast<std::uint8_t>(h->failures_in_last(3));
  v.failures_last10 = static_cast<std::uint8_t>(h->failures_in_last(10));
  if (auto r = h->runs_since_failure()) v.runs_since_failure = *r;
  const double p = h->failure_rate(prior, 1.0);
  v.failure_log_odds = std::log(p / (1.0 - p));
  v.flip_rate = h->flip_rate();
  v.duration = h->median_recent_duration();
  return v;
}

std::size_t failure_states() noexcept { return product(kFailureRadices); }
std::size_t duration_states() noexcept { return product(kDurationRadices); }

PairStates encode(const TestView& a, const TestView& b) noexcept {
  const std::uint32_t f = flags(a, b);
  const int f3 = sign(static_cast<long>(a.failures_last3) - static_cast<long>(b.failures_last3));
  const int odds = bucket(a.failure_log_odds - b.failure_log_odds, 0.75, kOddsRadius);
  // Fewer runs since the failure = failed more recently = +1 for a.
  const int recency = sign(static_cast<long>(b.runs_since_failure) - static_cast<long>(a.runs_since_failure));
  const std::uint32_t fd[] = {f, static_cast<std::uint32_t>(f3 + 1), static_cast<std::uint32_t>(odds + kOddsRadius),
                              static_cast<std::uint32_t>(recency + 1)};
  const double ratio = std::log((a.duration + 1e-3) / (b.duration + 1e-3));
  const int dur = bucket(ratio, 0.5, kDurationRadius);
  const std::uint32_t dd[] = {f, static_cast<std::uint32_t>(dur + kDurationRadius)};
  return {pack(kFailureRadices, fd), pack(kDurationRadices, dd)};
}

std::uint32_t mirror_failure(std::uint32_t s) noexcept { return mirror(kFailureRadices, s); }
std::uint32_t mirror_duration(std::uint32_t s) noexcept { return mirror(kDurationRadices, s); }

}  // namespace qprio::tcp
