#include "server/service/subset_report.h"

#include <algorithm>
#include <limits>

#include "core/tcp/subset.h"

namespace qprio::server {

namespace {

// The same slack as tcp::caught_within and tcp::fill_time_budget: a share equal to the limit fits.
bool within(double x, double share) noexcept { return x <= share * (1.0 + 1e-12) + 1e-12; }

std::optional<double> median_with_misses(std::vector<double> seconds, std::size_t missed) {
  const std::size_t n = seconds.size();
  if (n == 0 || 2 * missed > n) return std::nullopt;
  std::sort(seconds.begin(), seconds.end());  // the missed ones (infinite) last
  if (n % 2 == 1) return seconds[n / 2];
  const double lower = seconds[n / 2 - 1], upper = seconds[n / 2];
  if (upper == std::numeric_limits<double>::infinity()) return lower;
  return (lower + upper) / 2.0;
}

}  // namespace

std::vector<double> first_failure_shares(std::span<const store::SubsetCycle> cycles) {
  std::vector<double> shares;
  shares.reserve(cycles.size());
  for (const auto& c : cycles)
    if (!c.detections.empty()) shares.push_back(c.detections.front());
  return shares;
}

SubsetFigures subset_figures(std::span<const store::SubsetCycle> cycles, double share) {
  SubsetFigures f;
  f.share = share;
  f.time_saved = 1.0 - share;
  if (cycles.empty()) return f;
  std::size_t caught_cycles = 0, missed = 0, failures = 0, caught_failures = 0;
  double saved = 0.0;
  std::vector<double> seconds;
  seconds.reserve(cycles.size());
  for (const auto& c : cycles) {
    failures += c.detections.size();
    for (double x : c.detections) caught_failures += within(x, share) ? 1 : 0;
    const bool caught = !c.detections.empty() && within(c.detections.front(), share);
    caught_cycles += caught ? 1 : 0;
    missed += caught ? 0 : 1;
    seconds.push_back(caught ? c.detections.front() * c.cycle_seconds : std::numeric_limits<double>::infinity());
    saved += (1.0 - share) * c.cycle_seconds;
  }
  const double n = static_cast<double>(cycles.size());
  f.failing_cycles_caught = static_cast<double>(caught_cycles) / n;
  if (failures > 0) f.failures_caught = static_cast<double>(caught_failures) / static_cast<double>(failures);
  f.median_first_failure_seconds = median_with_misses(std::move(seconds), missed);
  f.seconds_saved = saved / n;
  return f;
}

std::string too_few_cycles_reason(std::size_t cycles) {
  std::string reason = std::to_string(cycles);
  reason.append(cycles == 1 ? " failing cycle" : " failing cycles")
      .append(" evaluated; a confidence target needs ")
      .append(std::to_string(tcp::kMinConfidenceCycles));
  return reason;
}

}  // namespace qprio::server
