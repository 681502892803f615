#include "core/tcp/metrics.h"

#include <algorithm>
#include <numeric>
#include <vector>

namespace qprio::tcp {

namespace {

std::size_t count_failures(std::span<const RankedOutcome> ranked) {
  return static_cast<std::size_t>(std::count_if(ranked.begin(), ranked.end(), [](const RankedOutcome& o) { return o.failed; }));
}

// The optimal order's sort key: failing first, then shorter first.
bool optimal_before(const RankedOutcome& a, const RankedOutcome& b) {
  if (a.failed != b.failed) return a.failed;
  return a.duration < b.duration;
}

bool same_key(const RankedOutcome& a, const RankedOutcome& b) { return a.failed == b.failed && a.duration == b.duration; }

}  // namespace

std::optional<double> apfd(std::span<const RankedOutcome> ranked) {
  const std::size_t m = count_failures(ranked);
  if (m == 0) return std::nullopt;
  const auto n = static_cast<double>(ranked.size());
  double position_sum = 0.0;
  for (std::size_t i = 0; i < ranked.size(); ++i)
    if (ranked[i].failed) position_sum += static_cast<double>(i + 1);
  return 1.0 - position_sum / (n * static_cast<double>(m)) + 1.0 / (2.0 * n);
}

std::optional<double> apfdc(std::span<const RankedOutcome> ranked) {
  const std::size_t m = count_failures(ranked);
  if (m == 0) return std::nullopt;
  double total = 0.0;
  for (const RankedOutcome& o : ranked) total += o.duration;
  // Without any cost information every order costs the same per test, which is what APFD measures.
  if (total <= 0.0) return apfd(ranked);
  double suffix = 0.0;  // sum of t_j for j >= current position
  double numerator = 0.0;
  for (std::size_t i = ranked.size(); i-- > 0;) {
    suffix += ranked[i].duration;
    if (ranked[i].failed) numerator += suffix - ranked[i].duration / 2.0;
  }
  return numerator / (total * static_cast<double>(m));
}

std::optional<double> nrpa(std::span<const RankedOutcome> ranked) {
  const std::size_t n = ranked.size();
  if (n == 0) return std::nullopt;
  // The optimal order on flat keys. Which of several equal tests comes first changes nothing below (they
  // share one rank and the normaliser reads positions only), so the sort need not be stable.
  struct Keyed {
    RankedOutcome outcome;
    std::size_t index;
  };
  std::vector<Keyed> keyed(n);
  for (std::size_t i = 0; i < n; ++i) keyed[i] = {ranked[i], i};
  std::sort(keyed.begin(), keyed.end(), [](const Keyed& a, const Keyed& b) { return optimal_before(a.outcome, b.outcome); });
  std::vector<std::size_t> optimal(n);
  for (std::size_t p = 0; p < n; ++p) optimal[p] = keyed[p].index;

  // Equal tests share the mean of their optimal ranks, so no tie-break can move the score.
  std::vector<double> rank_star(n);
  const auto nd = static_cast<double>(n);
  double normaliser = 0.0;
  for (std::size_t begin = 0; begin < n;) {
    std::size_t end = begin + 1;
    while (end < n && same_key(ranked[optimal[begin]], ranked[optimal[end]])) ++end;
    const double shared = nd - static_cast<double>(begin + end - 1) / 2.0;
    for (std::size_t p = begin; p < end; ++p) {
      rank_star[optimal[p]] = shared;
      normaliser += shared * (nd - static_cast<double>(p));
    }
    begin = end;
  }
  double rpa = 0.0;
  for (std::size_t k = 0; k < n; ++k) rpa += rank_star[k] * (nd - static_cast<double>(k));
  return rpa / normaliser;
}

CycleScores score(std::span<const RankedOutcome> ranked) {
  return CycleScores{apfd(ranked), apfdc(ranked), nrpa(ranked)};
}

std::optional<double> first_failure_seconds(std::span<const RankedOutcome> ranked) {
  double spent = 0.0;
  for (const RankedOutcome& o : ranked) {
    spent += o.duration;
    if (o.failed) return spent;
  }
  return std::nullopt;
}

std::optional<double> first_failure_share(std::span<const RankedOutcome> ranked) {
  double total = 0.0;
  for (const RankedOutcome& o : ranked) total += o.duration;
  double spent = 0.0;
  for (std::size_t k = 0; k < ranked.size(); ++k) {
    spent += ranked[k].duration;
    if (ranked[k].failed)
      return total > 0.0 ? spent / total : static_cast<double>(k + 1) / static_cast<double>(ranked.size());
  }
  return std::nullopt;
}

void MetricMeans::add(const CycleScores& s, std::size_t ranked_tests) {
  ++cycles_;
  if (s.apfd) {
    apfd_sum_ += *s.apfd;
    ++apfd_n_;
  }
  if (s.apfdc) {
    apfdc_sum_ += *s.apfdc;
    ++apfdc_n_;
  }
  if (s.nrpa) {
    nrpa_sum_ += *s.nrpa;
    ++nrpa_n_;
    if (ranked_tests >= 6) {
      nrpa6_sum_ += *s.nrpa;
      ++nrpa6_n_;
    }
  }
}

namespace {
std::optional<double> mean(double sum, std::size_t n) {
  if (n == 0) return std::nullopt;
  return sum / static_cast<double>(n);
}
}  // namespace

std::optional<double> MetricMeans::apfd() const { return mean(apfd_sum_, apfd_n_); }
std::optional<double> MetricMeans::apfdc() const { return mean(apfdc_sum_, apfdc_n_); }
std::optional<double> MetricMeans::nrpa() const { return mean(nrpa_sum_, nrpa_n_); }
std::optional<double> MetricMeans::nrpa6() const { return mean(nrpa6_sum_, nrpa6_n_); }

}  // namespace qprio::tcp
