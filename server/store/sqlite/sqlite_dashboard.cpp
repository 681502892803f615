// Store's reads for the dashboard: per-cycle series, detection points, the project overview. Each on a
// pooled reader connection inside one read transaction (a single committed snapshot).
#include <string>

#include <nlohmann/json.hpp>

#include "server/store/sqlite/cycle_row.h"
#include "server/store/sqlite/sqlite_store.h"
#include "server/store/sqlite/transaction.h"

namespace qprio::store {

namespace {

std::optional<double> optional_double(const Statement& s, int column) {
  if (s.is_null(column)) return std::nullopt;
  return s.column_double(column);
}

std::vector<double> shares_column(const Statement& s, int column, std::string_view cycle) {
  try {
    const auto array = nlohmann::json::parse(s.column_text(column));
    std::vector<double> shares;
    shares.reserve(array.size());
    for (const auto& x : array) shares.push_back(x.get<double>());
    return shares;
  } catch (const nlohmann::json::exception& e) {
    throw StoreError(StoreErrorKind::corrupt,
                     "detection points of cycle '" + std::string(cycle) + "' are not a JSON array of numbers: " + e.what());
  }
}

}  // namespace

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
    row.cycle_seconds = optional_double(*s, 5);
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
    row.points.qprio = shares_column(*s, 3, row.cycle);
    row.points.baseline = shares_column(*s, 4, row.cycle);
    row.points.optimal = shares_column(*s, 5, row.cycle);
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
    auto s = reader->cached(
        "SELECT p.name,"
        " (SELECT count(*) FROM cycles c WHERE c.project_id = p.id),"
        " (SELECT count(*) FROM tests t WHERE t.project_id = p.id),"
        " (SELECT COALESCE(sum(c.failures), 0) FROM cycles c WHERE c.project_id = p.id),"
        " COALESCE((SELECT m.version FROM models m WHERE m.project_id = p.id), 0),"
        " (SELECT c.client_id FROM cycles c WHERE c.project_id = p.id ORDER BY c.seq DESC LIMIT 1),"
        " (SELECT c.created_at FROM cycles c WHERE c.project_id = p.id ORDER BY c.seq DESC LIMIT 1),"
        " p.id"
        " FROM projects p ORDER BY p.name");
    while (s->step()) {
      ProjectOverview o;
      o.counts.project = std::string(s->column_text(0));
      o.counts.cycles = static_cast<std::uint64_t>(s->column_int(1));
      o.counts.tests = static_cast<std::uint64_t>(s->column_int(2));
      o.counts.failures = static_cast<std::uint64_t>(s->column_int(3));
      o.counts.model_version = static_cast<std::uint64_t>(s->column_int(4));
      if (!s->is_null(5)) o.counts.last_cycle = std::string(s->column_text(5));
      if (!s->is_null(6)) o.last_cycle_at_ms = s->column_int(6);
      ids.push_back(s->column_int(7));
      out.push_back(std::move(o));
    }
  }
  auto s = reader->cached(
      "SELECT e.apfdc, e.baseline_apfdc FROM cycles c JOIN evaluations e ON e.cycle_id = c.id"
      " WHERE c.project_id = ?1 AND c.failures > 0 ORDER BY c.seq DESC LIMIT ?2");
  for (std::size_t i = 0; i < out.size(); ++i) {
    s->reset();
    s->bind_int(1, ids[i]).bind_int(2, static_cast<std::int64_t>(failing_window));
    double sum = 0.0, baseline_sum = 0.0;
    std::size_t n = 0, baseline_n = 0;
    std::vector<std::optional<double>> trend;
    while (s->step()) {
      const auto apfdc = optional_double(*s, 0);
      const auto baseline = optional_double(*s, 1);
      if (apfdc) sum += *apfdc, ++n;
      if (baseline) baseline_sum += *baseline, ++baseline_n;
      trend.push_back(apfdc);
    }
    ProjectOverview& o = out[i];
    o.failing_cycles = trend.size();
    if (n) o.mean_apfdc = sum / static_cast<double>(n);
    if (baseline_n) o.mean_baseline_apfdc = baseline_sum / static_cast<double>(baseline_n);
    o.apfdc_trend.assign(trend.rbegin(), trend.rend());
  }
  return out;
}

}  // namespace qprio::store
