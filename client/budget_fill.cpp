#include "client/budget_fill.h"

#include <algorithm>

namespace qprio::client {

BudgetFill fill_budget(std::span<const std::string> order, const std::unordered_map<std::string, double>& expected,
                       double unknown_seconds, double budget_seconds) {
  BudgetFill fill;
  // A relative slack so that durations summed in another order (as qpriod does) still fit.
  const double limit = budget_seconds * (1.0 + 1e-12) + 1e-12;
  for (const std::string& test : order) {
    const auto it = expected.find(test);
    const double d = it == expected.end() ? unknown_seconds : it->second;
    if (fill.expected_seconds + d <= limit) {
      fill.selected.push_back(test);
      fill.expected_seconds += d;
    }
  }
  if (fill.selected.empty() && !order.empty()) {
    const auto it = expected.find(order.front());
    fill.selected.push_back(order.front());
    fill.expected_seconds = it == expected.end() ? unknown_seconds : it->second;
    fill.forced_first = true;
  }
  return fill;
}

RecentDurations expected_durations(const std::vector<std::unordered_map<std::string, double>>& newest_first) {
  std::unordered_map<std::string, std::vector<double>> seen;
  for (const auto& cycle : newest_first)
    for (const auto& [test, duration] : cycle) {
      std::vector<double>& v = seen[test];
      if (v.size() < 3) v.push_back(duration);
    }
  RecentDurations out;
  double sum = 0.0;
  for (auto& [test, v] : seen) {
    std::sort(v.begin(), v.end());
    const double median = v.size() == 2 ? (v[0] + v[1]) / 2.0 : v[v.size() / 2];
    out.expected.emplace(test, median);
    sum += median;
  }
  out.unknown_seconds = out.expected.empty() ? 0.0 : sum / static_cast<double>(out.expected.size());
  return out;
}

}  // namespace qprio::client
