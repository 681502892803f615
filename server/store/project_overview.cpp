#include "server/store/project_overview.h"

#include <vector>

namespace qprio::store {

std::string list_projects_sql(SqlDialect dialect) {
  return "SELECT " + std::string(kCountsColumns) + " FROM projects p ORDER BY p.name" +
         std::string(by_name_order(dialect));
}

std::string project_counts_sql(SqlDialect dialect) {
  return in_dialect("SELECT " + std::string(kCountsColumns) + ", p.id FROM projects p WHERE p.name = ?1", dialect);
}

std::string evaluation_means_sql(SqlDialect dialect) {
  return in_dialect(
      "SELECT count(*), avg(e.apfd), avg(e.apfdc), avg(e.nrpa),"
      "       avg(e.baseline_apfd), avg(e.baseline_apfdc), avg(e.baseline_nrpa)"
      "  FROM evaluations e JOIN cycles c ON c.id = e.cycle_id WHERE c.project_id = ?1",
      dialect);
}

std::string overview_projects_sql(SqlDialect dialect) {
  return "SELECT " + std::string(kCountsColumns) +
         ", (SELECT c.created_at FROM cycles c WHERE c.project_id = p.id ORDER BY c.seq DESC LIMIT 1), p.id"
         " FROM projects p ORDER BY p.name" +
         std::string(by_name_order(dialect));
}

std::string failing_window_sql(SqlDialect dialect) {
  return in_dialect(
      "SELECT e.apfdc, e.baseline_apfdc FROM cycles c JOIN evaluations e ON e.cycle_id = c.id"
      " WHERE c.project_id = ?1 AND c.failures > 0 ORDER BY c.seq DESC LIMIT ?2",
      dialect);
}

void summarise_failing_window(ProjectOverview& overview, std::span<const FailingCycleScores> newest_first) {
  double sum = 0.0, baseline_sum = 0.0;
  std::size_t n = 0, baseline_n = 0;
  std::vector<std::optional<double>> trend;
  trend.reserve(newest_first.size());
  for (const FailingCycleScores& scores : newest_first) {
    if (scores.apfdc) sum += *scores.apfdc, ++n;
    if (scores.baseline_apfdc) baseline_sum += *scores.baseline_apfdc, ++baseline_n;
    trend.push_back(scores.apfdc);
  }
  overview.failing_cycles = trend.size();
  if (n) overview.mean_apfdc = sum / static_cast<double>(n);
  if (baseline_n) overview.mean_baseline_apfdc = baseline_sum / static_cast<double>(baseline_n);
  overview.apfdc_trend.assign(trend.rbegin(), trend.rend());
}

}  // namespace qprio::store
