#include "core/tcp/subset.h"

#include <algorithm>
#include <cmath>

namespace qprio::tcp {

namespace {

bool runs(std::span<const bool> runnable, std::size_t k) noexcept { return runnable.empty() || runnable[k]; }

}  // namespace

Selection fill_time_budget(std::span<const double> expected, double budget_seconds, std::span<const bool> runnable) {
  Selection out;
  const double limit = budget_seconds * (1.0 + 1e-12) + 1e-12;
  double left = limit;
  for (std::size_t k = 0; k < expected.size(); ++k) {
    if (!runs(runnable, k)) continue;
    if (expected[k] <= left) {
      out.positions.push_back(k);
      out.expected_seconds += expected[k];
      left -= expected[k];
    }
  }
  if (out.positions.empty() && !expected.empty()) {
    std::size_t first = 0;
    while (first < expected.size() && !runs(runnable, first)) ++first;
    if (first == expected.size()) first = 0;  // nothing will run: the first test stands for the order
    out.positions.push_back(first);
    out.expected_seconds = expected[first];
    out.forced_first = true;
  }
  return out;
}

RankObjective objective_of_share(std::optional<double> share) noexcept {
  return share && *share < 1.0 ? RankObjective::first_failure : RankObjective::all_failures;
}

Selection select_all(std::span<const double> expected) {
  Selection out;
  out.positions.resize(expected.size());
  for (std::size_t k = 0; k < expected.size(); ++k) {
    out.positions[k] = k;
    out.expected_seconds += expected[k];
  }
  return out;
}

double share_for_confidence(std::span<const double> first_failure_shares, double confidence) {
  std::vector<double> sorted(first_failure_shares.begin(), first_failure_shares.end());
  std::sort(sorted.begin(), sorted.end());
  // The smallest count c with c / (n + 1) >= confidence: a new exchangeable share is equally likely to
  // fall in each of the n + 1 gaps the sorted shares leave, and the c-th smallest covers c of them.
  const double n = static_cast<double>(sorted.size());
  std::size_t needed = static_cast<std::size_t>(std::ceil(confidence * (n + 1.0) - 1e-9));
  needed = std::clamp<std::size_t>(needed, 1, sorted.size());
  return sorted[needed - 1];
}

double caught_within(std::span<const double> first_failure_shares, double share) noexcept {
  if (first_failure_shares.empty()) return 0.0;
  std::size_t caught = 0;
  for (double s : first_failure_shares) caught += s <= share * (1.0 + 1e-12) + 1e-12 ? 1 : 0;
  return static_cast<double>(caught) / static_cast<double>(first_failure_shares.size());
}

}  // namespace qprio::tcp
