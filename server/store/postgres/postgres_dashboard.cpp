// PostgresStore's reads for the dashboard: per-cycle series, detection points, the project overview.
// Each in one snapshot (pg_snapshot.h). Thread-safe as PostgresStore.
#include <string>

#include "server/store/evaluation_columns.h"
#include "server/store/postgres/pg_rows.h"
#include "server/store/postgres/pg_snapshot.h"
#include "server/store/postgres/postgres_store.h"
#include "server/store/project_overview.h"
#include "server/store/share_list.h"

namespace qprio::store {

using pg::PgConnection;
using pg::PgParams;
using pg::PgResult;

std::optional<std::vector<CycleSeriesRow>> PostgresStore::cycle_series(std::string_view project,
                                                                       std::size_t limit) const {
  static const std::string sql =
      "SELECT * FROM ("
      "  SELECT c.seq, c.client_id, c.created_at, c.tests, c.failures, d.cycle_seconds, c.changed_file_count, " +
      std::string(kEvaluationColumns) +
      "    FROM cycles c JOIN evaluations e ON e.cycle_id = c.id LEFT JOIN cycle_detections d ON d.cycle_id = c.id"
      "   WHERE c.project_id = $1 ORDER BY c.seq DESC LIMIT $2"
      ") newest ORDER BY seq ASC";
  return pg::read_project(queries_, project, [&](PgConnection& c, std::int64_t project_id) {
    const PgResult r = c.exec(sql, PgParams().integer(project_id).integer(static_cast<std::int64_t>(limit)),
                              "reading the cycle series");
    std::vector<CycleSeriesRow> rows;
    for (int i = 0; i < r.rows(); ++i) {
      CycleSeriesRow row;
      row.seq = static_cast<std::uint64_t>(r.integer(i, 0));
      row.cycle = std::string(r.text(i, 1));
      row.created_at_ms = r.integer(i, 2);
      row.tests = static_cast<std::uint32_t>(r.integer(i, 3));
      row.failures = static_cast<std::uint32_t>(r.integer(i, 4));
      row.cycle_seconds = r.optional_real(i, 5);
      row.changed_files = static_cast<std::uint32_t>(r.integer(i, 6));
      row.evaluation = pg::read_evaluation(r, i, 7);
      rows.push_back(std::move(row));
    }
    return std::optional<std::vector<CycleSeriesRow>>(std::move(rows));
  });
}

std::optional<std::vector<CycleDetection>> PostgresStore::detections(std::string_view project,
                                                                     std::size_t limit) const {
  return pg::read_project(queries_, project, [&](PgConnection& c, std::int64_t project_id) {
    const PgResult r = c.exec(
        "SELECT c.client_id, c.failures, d.cycle_seconds, d.qprio, d.baseline, d.optimal"
        "  FROM cycles c JOIN cycle_detections d ON d.cycle_id = c.id"
        " WHERE c.project_id = $1 AND c.failures > 0 ORDER BY c.seq DESC LIMIT $2",
        PgParams().integer(project_id).integer(static_cast<std::int64_t>(limit)), "reading the detection points");
    std::vector<CycleDetection> rows;
    for (int i = 0; i < r.rows(); ++i) {
      CycleDetection row;
      row.cycle = std::string(r.text(i, 0));
      row.failures = static_cast<std::uint32_t>(r.integer(i, 1));
      row.points.cycle_seconds = r.real(i, 2);
      row.points.qprio = parse_share_list(r.text(i, 3), row.cycle);
      row.points.baseline = parse_share_list(r.text(i, 4), row.cycle);
      row.points.optimal = parse_share_list(r.text(i, 5), row.cycle);
      rows.push_back(std::move(row));
    }
    return std::optional<std::vector<CycleDetection>>(std::move(rows));
  });
}

std::vector<ProjectOverview> PostgresStore::overview(std::size_t failing_window) const {
  static const std::string projects_sql = overview_projects_sql(SqlDialect::postgres);
  static const std::string window_sql = failing_window_sql(SqlDialect::postgres);
  return pg::in_snapshot(queries_, [&](PgConnection& c) {
    std::vector<ProjectOverview> out;
    std::vector<std::int64_t> ids;
    {
      const PgResult r = c.exec(projects_sql, {}, "reading the overview");
      for (int i = 0; i < r.rows(); ++i) {
        ProjectOverview o;
        o.counts = pg::read_counts(r, i);
        if (!r.is_null(i, kCountsColumnCount)) o.last_cycle_at_ms = r.integer(i, kCountsColumnCount);
        ids.push_back(r.integer(i, kCountsColumnCount + 1));
        out.push_back(std::move(o));
      }
    }
    std::vector<FailingCycleScores> window;
    for (std::size_t k = 0; k < out.size(); ++k) {
      const PgResult r = c.exec(window_sql, PgParams().integer(ids[k]).integer(static_cast<std::int64_t>(failing_window)),
                                "reading the APFDc trend");
      window.clear();
      for (int i = 0; i < r.rows(); ++i) window.push_back({r.optional_real(i, 0), r.optional_real(i, 1)});
      summarise_failing_window(out[k], window);
    }
    return out;
  });
}

}  // namespace qprio::store
