// The time budget as a knapsack-style fill: walk the order once, first to last, and take every test
// whose expected duration still fits what is left of the budget, so one long test no longer blocks
// the short ones after it. The budget is the SUM of the selected tests' expected durations (serial
// test time, not wall time under -j). Pure functions; safe from any thread.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

namespace qprio::client {

struct BudgetFill {
  std::vector<std::string> selected;  // in priority order; never empty when the order is not
  double expected_seconds = 0.0;      // sum of the selected tests' expected durations
  bool forced_first = false;          // nothing fitted: the first test was taken anyway
};

// `expected` maps test -> expected seconds; a test without an entry costs `unknown_seconds`.
BudgetFill fill_budget(std::span<const std::string> order, const std::unordered_map<std::string, double>& expected,
                       double unknown_seconds, double budget_seconds);

// Each test's expected duration from recent cycles as qpriod reports them (GET .../cycles/{id}),
// newest first: the median of its last three recorded (non-skipped) durations, as qpriod estimates.
// Returns the per-test map; `unknown_seconds` is set to their mean (qpriod's cold-start estimate).
struct RecentDurations {
  std::unordered_map<std::string, double> expected;
  double unknown_seconds = 0.0;
};
RecentDurations expected_durations(const std::vector<std::unordered_map<std::string, double>>& newest_first);

}  // namespace qprio::client
