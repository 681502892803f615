// SqliteStore's reads for the dashboard: per-cycle series, detection points, the project overview. Each on a
// pooled reader connection inside one read transaction (a single committed snapshot).
#include <string>

#include "server/store/evaluation_columns.h"
#include "server/store/project_overview.h"
#include "server/store/share_list.h"
#include "server/store/sqlite/cycle_row.h"
#include "server/store/sqlite/sqlite_store.h"
#include "server/store/sqlite/transaction.h"

namespace qprio::store {

std::optional<std::vector<CycleSeriesRow>> SqliteStore::cycle_series(std::string_view project, std::size_t limit) const {
  auto reader = readers_.acquire();
  Transaction snapshot(*reader, TransactionMode::deferred);
  const auto project_id = find_project_id(*reader, project);
  if (!project_id) return std::nullopt;
  static const std::string sql =
      "SELECT * FROM ("
      "  SELECT c.seq, c.client_id, c.created_at, c.tests, c.failures, d.cycle_seconds, c.changed_file_count, " +
      std::string(kEvaluationColumns) +
      "    FROM cycles c JOIN evaluations e ON e.cycle_id = c.id LEFT JOIN cycle_detections d ON d.cycle_id = c.id"
      "   WHERE c.project_id = ?1 ORDER BY c.seq DESC LIMIT ?2"
      ") ORDER BY seq ASC";
  auto s = reader->cached(sql);
  s->bind_int(1, *project_id).bind_int(2, static_cast<std::int64_t>(limit));
  std::vector<CycleSeriesRow> rows;
  while (s->step()) {
    CycleSeriesRow row;
    row.seq = static_cast<std::uint64_t>(s->column_int(0));
    row.cycle = std::string(s->column_text(1));
    row.created_at_ms = s->column_int(2);
    row.tests = static_cast<std::uint32_t>(s->column_int(3));
    row.failures = static_cast<std::uint32_t>(s->column_int(4));
    row.cycle_seconds = s->column_optional_double(5);
    row.changed_files = static_cast<std::uint32_t>(s->column_int(6));
    row.evaluation = read_evaluation(*s, 7);
    rows.push_back(std::move(row));
  }
  return rows;
}

std::optional<std::vector<CycleDetection>> SqliteStore::detections(std::string_view project, std::size_t limit) const {
  auto reader = readers_.acquire();
  Transaction snapshot(*reader, TransactionMode::deferred);
  const auto project_id = find_project_id(*reader, project);
  if (!project_id) return std::nullopt;
  auto s = reader->cached(
      "SELECT c.client_id, c.failures, d.cycle_seconds, d.qprio, d.baseline, d.optimal"
      "  FROM cycles c JOIN cycle_detections d ON d.cycle_id = c.id"
      " WHERE c.project_id = ?1 AND c.failures > 0 ORDER BY c.seq DESC LIMIT ?2");
  s->bind_int(1, *project_id).bind_int(2, static_cast<std::int64_t>(limit));
  std::vector<CycleDetection> rows;
  while (s->step()) {
    CycleDetection row;
    row.cycle = std::string(s->column_text(0));
    row.failures = static_cast<std::uint32_t>(s->column_int(1));
    row.points.cycle_seconds = s->column_double(2);
    row.points.qprio = parse_share_list(s->column_text(3), row.cycle);
    row.points.baseline = parse_share_list(s->column_text(4), row.cycle);
    row.points.optimal = parse_share_list(s->column_text(5), row.cycle);
    rows.push_back(std::move(row));
  }
  return rows;
}

std::vector<ProjectOverview> SqliteStore::overview(std::size_t failing_window) const {
  auto reader = readers_.acquire();
  Transaction snapshot(*reader, TransactionMode::deferred);
  std::vector<ProjectOverview> out;
  std::vector<std::int64_t> ids;
  {
    static const std::string sql = overview_projects_sql(SqlDialect::sqlite);
    auto s = reader->cached(sql);
    while (s->step()) {
      ProjectOverview o;
      o.counts = read_counts(*s);
      if (!s->is_null(kCountsColumnCount)) o.last_cycle_at_ms = s->column_int(kCountsColumnCount);
      ids.push_back(s->column_int(kCountsColumnCount + 1));
      out.push_back(std::move(o));
    }
  }
  static const std::string window_sql = failing_window_sql(SqlDialect::sqlite);
  auto s = reader->cached(window_sql);
  std::vector<FailingCycleScores> window;
  for (std::size_t i = 0; i < out.size(); ++i) {
    s->reset();
    s->bind_int(1, ids[i]).bind_int(2, static_cast<std::int64_t>(failing_window));
    window.clear();
    while (s->step()) window.push_back({s->column_optional_double(0), s->column_optional_double(1)});
    summarise_failing_window(out[i], window);
  }
  return out;
}

}  // namespace qprio::store
