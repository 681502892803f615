// PostgresStore's reads: each on a pooled connection; those of several statements inside one
// REPEATABLE READ READ ONLY transaction, so they see a single committed snapshot as SQLite's do.
#include <algorithm>
#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "server/store/file_list.h"
#include "server/store/postgres/pg_rows.h"
#include "server/store/postgres/postgres_store.h"
#include "server/store/verdict_text.h"

namespace qprio::store {

using pg::PgParams;
using pg::PgResult;
using pg::PgTransaction;
using pg::PgTransactionMode;

namespace {

constexpr std::string_view kCountsColumns =
    "p.name,"
    " (SELECT count(*) FROM cycles c WHERE c.project_id = p.id),"
    " (SELECT count(*) FROM tests t WHERE t.project_id = p.id),"
    " (SELECT COALESCE(sum(c.failures), 0) FROM cycles c WHERE c.project_id = p.id),"
    " COALESCE((SELECT m.version FROM models m WHERE m.project_id = p.id), 0),"
    " (SELECT c.client_id FROM cycles c WHERE c.project_id = p.id ORDER BY c.seq DESC LIMIT 1)";

ProjectCounts read_counts(const PgResult& r, int row) {
  ProjectCounts counts;
  counts.project = std::string(r.text(row, 0));
  counts.cycles = static_cast<std::uint64_t>(r.integer(row, 1));
  counts.tests = static_cast<std::uint64_t>(r.integer(row, 2));
  counts.failures = static_cast<std::uint64_t>(r.integer(row, 3));
  counts.model_version = static_cast<std::uint64_t>(r.integer(row, 4));
  if (!r.is_null(row, 5)) counts.last_cycle = std::string(r.text(row, 5));
  return counts;
}

std::uint64_t last_seq(pg::PgConnection& c, std::int64_t project_id) {
  return static_cast<std::uint64_t>(c.exec("SELECT COALESCE(MAX(seq), 0) FROM cycles WHERE project_id = $1",
                                           PgParams().integer(project_id), "reading the newest cycle")
                                        .integer(0, 0));
}

ResultRecord read_result(const PgResult& r, int row, int first) {
  ResultRecord out;
  out.test = std::string(r.text(row, first));
  out.verdict = verdict_from_column(r.text(row, first + 1));
  out.duration = r.real(row, first + 2);
  out.flaky = r.integer(row, first + 3) != 0;
  out.runs = static_cast<std::uint32_t>(r.integer(row, first + 4));
  return out;
}

std::vector<double> shares_column(const PgResult& r, int row, int column, std::string_view cycle) {
  try {
    const auto array = nlohmann::json::parse(r.text(row, column));
    std::vector<double> shares;
    shares.reserve(array.size());
    for (const auto& x : array) shares.push_back(x.get<double>());
    return shares;
  } catch (const nlohmann::json::exception& e) {
    throw StoreError(StoreErrorKind::corrupt,
                     "detection points of cycle '" + std::string(cycle) + "' are not a JSON array of numbers: " + e.what());
  }
}

// The last-seen cycle: the larger of the tests row's and the history row's (schema 2).
constexpr std::string_view kTestRowColumns =
    "t.name, f.history, f.expected_duration, GREATEST(t.last_seen_seq, COALESCE(f.seen_seq, 0)), c.client_id";
constexpr std::string_view kTestRowJoins =
    "  FROM tests t LEFT JOIN test_histories f ON f.test_id = t.id"
    "  LEFT JOIN cycles c ON c.project_id = t.project_id AND c.seq = GREATEST(t.last_seen_seq, COALESCE(f.seen_seq, 0))";

TestHistoryRow read_test_row(const PgResult& r, int row) {
  TestHistoryRow out;
  out.test = std::string(r.text(row, 0));
  if (!r.is_null(row, 1)) out.history = r.bytes(row, 1);
  if (!r.is_null(row, 2)) out.expected_duration = r.real(row, 2);
  out.last_seen_seq = static_cast<std::uint64_t>(r.integer(row, 3));
  if (!r.is_null(row, 4)) out.last_seen_cycle = std::string(r.text(row, 4));
  return out;
}

}  // namespace

bool PostgresStore::project_exists(std::string_view project) const {
  auto c = queries_.acquire();
  return pg::find_project_id(*c, project).has_value();
}

std::optional<std::uint64_t> PostgresStore::model_version(std::string_view project) const {
  auto c = queries_.acquire();
  const PgResult r = c->exec(
      "SELECT COALESCE(m.version, 0) FROM projects p LEFT JOIN models m ON m.project_id = p.id WHERE p.name = $1",
      PgParams().text(project), "reading the model version");
  if (r.rows() == 0) return std::nullopt;
  return static_cast<std::uint64_t>(r.integer(0, 0));
}

std::optional<StoredCycle> PostgresStore::find_cycle(std::string_view project, std::string_view cycle_id) const {
  auto c = queries_.acquire();
  const PgResult r = c->exec(
      "SELECT p.id FROM projects p WHERE p.name = $1", PgParams().text(project), "finding the project");
  if (r.rows() == 0) return std::nullopt;
  return pg::find_cycle_row(*c, r.integer(0, 0), project, cycle_id);
}

std::optional<CycleResults> PostgresStore::cycle_results(std::string_view project, std::string_view cycle_id) const {
  auto lease = queries_.acquire();
  pg::PgConnection& c = *lease;
  PgTransaction snapshot(c, PgTransactionMode::snapshot);
  const auto project_id = pg::find_project_id(c, project);
  if (!project_id) return std::nullopt;
  auto cycle = pg::find_cycle_row(c, *project_id, project, cycle_id);
  if (!cycle) return std::nullopt;
  CycleResults out;
  out.cycle = std::move(*cycle);
  const PgResult r = c.exec(
      "SELECT t.name, r.verdict, r.duration, r.flaky, r.runs"
      "  FROM results r JOIN cycles c ON c.id = r.cycle_id JOIN tests t ON t.id = r.test_id"
      " WHERE c.project_id = $1 AND c.client_id = $2 ORDER BY t.name COLLATE \"C\"",
      PgParams().integer(*project_id).text(cycle_id), "reading the results");
  out.results.reserve(static_cast<std::size_t>(r.rows()));
  for (int i = 0; i < r.rows(); ++i) out.results.push_back(read_result(r, i, 0));
  out.results_pruned = out.results.empty() && out.cycle.tests > 0;
  const PgResult files =
      c.exec("SELECT changed_files, executed_order, revision FROM cycles WHERE project_id = $1 AND client_id = $2",
             PgParams().integer(*project_id).text(cycle_id), "reading the changed files");
  if (files.rows() > 0) {
    if (!files.is_null(0, 0)) {
      out.changed_files = file_list_from_column(files.text(0, 0), "changed files of cycle '" + std::string(cycle_id) + "'");
    }
    if (!files.is_null(0, 1)) {
      out.executed_order = file_list_from_column(files.text(0, 1), "executed order of cycle '" + std::string(cycle_id) + "'");
    }
    if (!files.is_null(0, 2)) out.revision = std::string(files.text(0, 2));
  }
  snapshot.commit();
  return out;
}

std::optional<ServedOrder> PostgresStore::find_served_order(std::string_view project, std::string_view cycle_id) const {
  auto c = queries_.acquire();
  const PgResult r = c->exec(
      "SELECT s.test_order, s.model_version, s.created_at, s.changed_files"
      "  FROM served_orders s JOIN projects p ON p.id = s.project_id WHERE p.name = $1 AND s.client_id = $2",
      PgParams().text(project).text(cycle_id), "reading the served order");
  if (r.rows() == 0) return std::nullopt;
  ServedOrder served;
  try {
    const auto array = nlohmann::json::parse(r.text(0, 0));
    served.order.reserve(array.size());
    for (const auto& name : array) served.order.push_back(name.get<std::string>());
  } catch (const nlohmann::json::exception& e) {
    throw StoreError(StoreErrorKind::corrupt, "served order of cycle '" + std::string(cycle_id) + "' of project '" +
                                                  std::string(project) + "' is not a JSON array of names: " + e.what());
  }
  served.model_version = static_cast<std::uint64_t>(r.integer(0, 1));
  served.created_at_ms = r.integer(0, 2);
  if (!r.is_null(0, 3)) {
    served.changed_files =
        file_list_from_column(r.text(0, 3), "changed files of the served order for cycle '" + std::string(cycle_id) + "'");
  }
  return served;
}

std::optional<PendingChange> PostgresStore::pending_change(std::string_view project) const {
  auto c = queries_.acquire();
  // One statement, one snapshot: the newest served id no cycle was posted under, then its files.
  const PgResult r = c->exec(
      "WITH newest AS (SELECT s.project_id, s.client_id FROM served_orders s"
      "                 WHERE s.project_id = (SELECT id FROM projects WHERE name = $1)"
      "                   AND NOT EXISTS (SELECT 1 FROM cycles c"
      "                                    WHERE c.project_id = s.project_id AND c.client_id = s.client_id)"
      "                 ORDER BY s.created_at DESC, s.client_id COLLATE \"C\" DESC LIMIT 1)"
      " SELECT n.client_id, s.changed_files FROM newest n"
      "   JOIN served_orders s ON s.project_id = n.project_id AND s.client_id = n.client_id",
      PgParams().text(project), "reading the pending change");
  if (r.rows() == 0) return std::nullopt;
  PendingChange pending;
  pending.cycle = std::string(r.text(0, 0));
  if (!r.is_null(0, 1)) {
    pending.changed_files =
        file_list_from_column(r.text(0, 1), "changed files of the served order for cycle '" + pending.cycle + "'");
  }
  return pending;
}

std::optional<ProjectState> PostgresStore::load_project_state(std::string_view project) const {
  auto lease = queries_.acquire();
  pg::PgConnection& c = *lease;
  PgTransaction snapshot(c, PgTransactionMode::snapshot);
  const auto project_id = pg::find_project_id(c, project);
  if (!project_id) return std::nullopt;
  ProjectState state;
  {
    const PgResult r = c.exec(
        "SELECT m.version, m.model_blob, m.hyperparameters, m.cycles_seen, e.evidence, e.seq"
        "  FROM models m LEFT JOIN change_evidence e ON e.project_id = m.project_id WHERE m.project_id = $1",
                              PgParams().integer(*project_id), "reading the model");
    if (r.rows() > 0) {
      ModelRecord model;
      model.version = static_cast<std::uint64_t>(r.integer(0, 0));
      model.model_blob = r.bytes(0, 1);
      model.hyperparameters = std::string(r.text(0, 2));
      model.cycles_seen = static_cast<std::uint64_t>(r.integer(0, 3));
      if (!r.is_null(0, 4)) model.change_evidence = r.bytes(0, 4);
      if (!r.is_null(0, 5)) model.change_evidence_seq = static_cast<std::uint64_t>(r.integer(0, 5));
      state.cycles_seen = model.cycles_seen;
      state.model = std::move(model);
    }
  }
  {
    const PgResult r = c.exec(
        "SELECT t.name, f.history, f.runs, f.last_verdict, f.expected_duration, f.last_seen_seq, f.model_id"
        "  FROM tests t JOIN test_histories f ON f.test_id = t.id WHERE t.project_id = $1"
        // In the prioritizer's id order (schema 3), which restore keeps: the change evidence is keyed by it.
        " ORDER BY f.model_id, t.name COLLATE \"C\"",
        PgParams().integer(*project_id), "reading the histories");
    state.histories.reserve(static_cast<std::size_t>(r.rows()));
    for (int i = 0; i < r.rows(); ++i) {
      TestHistoryRecord f;
      f.test = std::string(r.text(i, 0));
      f.history = r.bytes(i, 1);
      f.runs = static_cast<std::uint64_t>(r.integer(i, 2));
      if (!r.is_null(i, 3)) f.last_verdict = verdict_from_column(r.text(i, 3));
      f.expected_duration = r.real(i, 4);
      f.last_seen_seq = static_cast<std::uint64_t>(r.integer(i, 5));
      f.model_id = static_cast<std::uint64_t>(r.integer(i, 6));
      state.histories.push_back(std::move(f));
    }
  }
  {
    // What the cycles after the evidence checkpoint taught it (schema 3), replayed onto it by the loader.
    const PgResult r = c.exec(
        "SELECT seq, changed_files, change_failures FROM cycles"
        " WHERE project_id = $1 AND seq > $2 AND changed_files IS NOT NULL ORDER BY seq",
        PgParams().integer(*project_id).integer(static_cast<std::int64_t>(state.model ? state.model->change_evidence_seq : 0)),
        "reading the change log");
    state.change_log.reserve(static_cast<std::size_t>(r.rows()));
    for (int i = 0; i < r.rows(); ++i) {
      ChangeLogEntry entry;
      entry.seq = static_cast<std::uint64_t>(r.integer(i, 0));
      const std::string what = "cycle " + std::to_string(entry.seq) + " of project '" + std::string(project) + "'";
      entry.changed_files = file_list_from_column(r.text(i, 1), "changed files of " + what);
      if (!r.is_null(i, 2)) entry.failures = id_list_from_column(r.text(i, 2), "change failures of " + what);
      state.change_log.push_back(std::move(entry));
    }
  }
  state.last_seq = last_seq(c, *project_id);
  snapshot.commit();
  return state;
}

std::vector<std::string> PostgresStore::recent_tests(std::string_view project, std::uint64_t n_cycles) const {
  auto lease = queries_.acquire();
  pg::PgConnection& c = *lease;
  PgTransaction snapshot(c, PgTransactionMode::snapshot);
  std::vector<std::string> names;
  const auto project_id = pg::find_project_id(c, project);
  if (!project_id || n_cycles == 0) return names;
  const std::uint64_t newest = last_seq(c, *project_id);
  const std::uint64_t after = newest > n_cycles ? newest - n_cycles : 0;
  const PgResult r = c.exec(
      "SELECT t.name FROM tests t LEFT JOIN test_histories f ON f.test_id = t.id"
      " WHERE t.project_id = $1 AND GREATEST(t.last_seen_seq, COALESCE(f.seen_seq, 0)) > $2"
      " ORDER BY t.name COLLATE \"C\"",
      PgParams().integer(*project_id).integer(static_cast<std::int64_t>(after)), "reading the recent tests");
  names.reserve(static_cast<std::size_t>(r.rows()));
  for (int i = 0; i < r.rows(); ++i) names.emplace_back(r.text(i, 0));
  snapshot.commit();
  return names;
}

std::vector<ProjectCounts> PostgresStore::list_projects() const {
  auto c = queries_.acquire();
  const PgResult r =
      c->exec("SELECT " + std::string(kCountsColumns) + " FROM projects p ORDER BY p.name COLLATE \"C\"", {}, "listing projects");
  std::vector<ProjectCounts> projects;
  for (int i = 0; i < r.rows(); ++i) projects.push_back(read_counts(r, i));
  return projects;
}

std::optional<ProjectSummary> PostgresStore::project_summary(std::string_view project) const {
  auto lease = queries_.acquire();
  pg::PgConnection& c = *lease;
  PgTransaction snapshot(c, PgTransactionMode::snapshot);
  ProjectSummary summary;
  std::int64_t project_id = 0;
  {
    const PgResult r = c.exec("SELECT " + std::string(kCountsColumns) + ", p.id FROM projects p WHERE p.name = $1",
                              PgParams().text(project), "reading the project");
    if (r.rows() == 0) return std::nullopt;
    summary.counts = read_counts(r, 0);
    project_id = r.integer(0, 6);
  }
  const PgResult r = c.exec(
      "SELECT count(*), avg(e.apfd), avg(e.apfdc), avg(e.nrpa),"
      "       avg(e.baseline_apfd), avg(e.baseline_apfdc), avg(e.baseline_nrpa)"
      "  FROM evaluations e JOIN cycles c ON c.id = e.cycle_id WHERE c.project_id = $1",
      PgParams().integer(project_id), "reading the evaluation means");
  summary.evaluation.cycles = static_cast<std::uint64_t>(r.integer(0, 0));
  summary.evaluation.mean_apfd = r.optional_real(0, 1);
  summary.evaluation.mean_apfdc = r.optional_real(0, 2);
  summary.evaluation.mean_nrpa = r.optional_real(0, 3);
  summary.evaluation.mean_baseline_apfd = r.optional_real(0, 4);
  summary.evaluation.mean_baseline_apfdc = r.optional_real(0, 5);
  summary.evaluation.mean_baseline_nrpa = r.optional_real(0, 6);
  snapshot.commit();
  return summary;
}

std::optional<std::vector<CycleEvaluation>> PostgresStore::evaluations(std::string_view project,
                                                                       std::size_t limit) const {
  auto lease = queries_.acquire();
  pg::PgConnection& c = *lease;
  PgTransaction snapshot(c, PgTransactionMode::snapshot);
  const auto project_id = pg::find_project_id(c, project);
  if (!project_id) return std::nullopt;
  static const std::string sql =
      "SELECT * FROM ("
      "  SELECT c.seq, c.client_id, c.tests, c.failures, " + std::string(pg::kEvaluationColumns) +
      "    FROM cycles c JOIN evaluations e ON e.cycle_id = c.id"
      "   WHERE c.project_id = $1 ORDER BY c.seq DESC LIMIT $2"
      ") newest ORDER BY seq ASC";
  const PgResult r = c.exec(sql, PgParams().integer(*project_id).integer(static_cast<std::int64_t>(limit)),
                            "reading the evaluations");
  std::vector<CycleEvaluation> rows;
  rows.reserve(static_cast<std::size_t>(r.rows()));
  for (int i = 0; i < r.rows(); ++i) {
    CycleEvaluation row;
    row.cycle = std::string(r.text(i, 1));
    row.tests = static_cast<std::uint32_t>(r.integer(i, 2));
    row.failures = static_cast<std::uint32_t>(r.integer(i, 3));
    row.evaluation = pg::read_evaluation(r, i, 4);
    rows.push_back(std::move(row));
  }
  snapshot.commit();
  return rows;
}

std::optional<std::vector<CycleSeriesRow>> PostgresStore::cycle_series(std::string_view project,
                                                                       std::size_t limit) const {
  auto lease = queries_.acquire();
  pg::PgConnection& c = *lease;
  PgTransaction snapshot(c, PgTransactionMode::snapshot);
  const auto project_id = pg::find_project_id(c, project);
  if (!project_id) return std::nullopt;
  static const std::string sql =
      "SELECT * FROM ("
      "  SELECT c.seq, c.client_id, c.created_at, c.tests, c.failures, d.cycle_seconds, c.changed_file_count, " +
      std::string(pg::kEvaluationColumns) +
      "    FROM cycles c JOIN evaluations e ON e.cycle_id = c.id LEFT JOIN cycle_detections d ON d.cycle_id = c.id"
      "   WHERE c.project_id = $1 ORDER BY c.seq DESC LIMIT $2"
      ") newest ORDER BY seq ASC";
  const PgResult r = c.exec(sql, PgParams().integer(*project_id).integer(static_cast<std::int64_t>(limit)),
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
  snapshot.commit();
  return rows;
}

std::optional<std::vector<CycleDetection>> PostgresStore::detections(std::string_view project,
                                                                     std::size_t limit) const {
  auto lease = queries_.acquire();
  pg::PgConnection& c = *lease;
  PgTransaction snapshot(c, PgTransactionMode::snapshot);
  const auto project_id = pg::find_project_id(c, project);
  if (!project_id) return std::nullopt;
  const PgResult r = c.exec(
      "SELECT c.client_id, c.failures, d.cycle_seconds, d.qprio, d.baseline, d.optimal"
      "  FROM cycles c JOIN cycle_detections d ON d.cycle_id = c.id"
      " WHERE c.project_id = $1 AND c.failures > 0 ORDER BY c.seq DESC LIMIT $2",
      PgParams().integer(*project_id).integer(static_cast<std::int64_t>(limit)), "reading the detection points");
  std::vector<CycleDetection> rows;
  for (int i = 0; i < r.rows(); ++i) {
    CycleDetection row;
    row.cycle = std::string(r.text(i, 0));
    row.failures = static_cast<std::uint32_t>(r.integer(i, 1));
    row.points.cycle_seconds = r.real(i, 2);
    row.points.qprio = shares_column(r, i, 3, row.cycle);
    row.points.baseline = shares_column(r, i, 4, row.cycle);
    row.points.optimal = shares_column(r, i, 5, row.cycle);
    rows.push_back(std::move(row));
  }
  snapshot.commit();
  return rows;
}

std::vector<ProjectOverview> PostgresStore::overview(std::size_t failing_window) const {
  auto lease = queries_.acquire();
  pg::PgConnection& c = *lease;
  PgTransaction snapshot(c, PgTransactionMode::snapshot);
  std::vector<ProjectOverview> out;
  std::vector<std::int64_t> ids;
  {
    const PgResult r = c.exec(
        "SELECT " + std::string(kCountsColumns) +
            ", (SELECT c.created_at FROM cycles c WHERE c.project_id = p.id ORDER BY c.seq DESC LIMIT 1), p.id"
            " FROM projects p ORDER BY p.name COLLATE \"C\"",
        {}, "reading the overview");
    for (int i = 0; i < r.rows(); ++i) {
      ProjectOverview o;
      o.counts = read_counts(r, i);
      if (!r.is_null(i, 6)) o.last_cycle_at_ms = r.integer(i, 6);
      ids.push_back(r.integer(i, 7));
      out.push_back(std::move(o));
    }
  }
  for (std::size_t k = 0; k < out.size(); ++k) {
    const PgResult r = c.exec(
        "SELECT e.apfdc, e.baseline_apfdc FROM cycles c JOIN evaluations e ON e.cycle_id = c.id"
        " WHERE c.project_id = $1 AND c.failures > 0 ORDER BY c.seq DESC LIMIT $2",
        PgParams().integer(ids[k]).integer(static_cast<std::int64_t>(failing_window)), "reading the APFDc trend");
    double sum = 0.0, baseline_sum = 0.0;
    std::size_t n = 0, baseline_n = 0;
    std::vector<std::optional<double>> trend;
    for (int i = 0; i < r.rows(); ++i) {
      const auto apfdc = r.optional_real(i, 0);
      const auto baseline = r.optional_real(i, 1);
      if (apfdc) sum += *apfdc, ++n;
      if (baseline) baseline_sum += *baseline, ++baseline_n;
      trend.push_back(apfdc);
    }
    ProjectOverview& o = out[k];
    o.failing_cycles = trend.size();
    if (n) o.mean_apfdc = sum / static_cast<double>(n);
    if (baseline_n) o.mean_baseline_apfdc = baseline_sum / static_cast<double>(baseline_n);
    o.apfdc_trend.assign(trend.rbegin(), trend.rend());
  }
  snapshot.commit();
  return out;
}

std::vector<std::optional<std::string>> PostgresStore::cycle_ids(std::string_view project,
                                                                 std::span<const std::uint64_t> seqs) const {
  std::vector<std::optional<std::string>> ids(seqs.size());
  if (seqs.empty()) return ids;
  auto lease = queries_.acquire();
  pg::PgConnection& c = *lease;
  PgTransaction snapshot(c, PgTransactionMode::snapshot);
  const auto project_id = pg::find_project_id(c, project);
  if (!project_id) return ids;
  // One statement for all of them: an array of the sequence numbers, looked up on (project_id, seq).
  std::string array = "{";
  for (std::size_t i = 0; i < seqs.size(); ++i) {
    if (i) array += ',';
    array += std::to_string(seqs[i]);
  }
  array += '}';
  const PgResult r = c.exec("SELECT seq, client_id FROM cycles WHERE project_id = $1 AND seq = ANY($2::bigint[])",
                            PgParams().integer(*project_id).text(array), "reading cycle ids");
  std::map<std::uint64_t, std::string> by_seq;
  for (int i = 0; i < r.rows(); ++i) by_seq.emplace(static_cast<std::uint64_t>(r.integer(i, 0)), std::string(r.text(i, 1)));
  for (std::size_t i = 0; i < seqs.size(); ++i) {
    if (const auto it = by_seq.find(seqs[i]); it != by_seq.end()) ids[i] = it->second;
  }
  snapshot.commit();
  return ids;
}

std::optional<TestResults> PostgresStore::test_results(std::string_view project, std::string_view test,
                                                       std::size_t limit) const {
  auto lease = queries_.acquire();
  pg::PgConnection& c = *lease;
  PgTransaction snapshot(c, PgTransactionMode::snapshot);
  const auto project_id = pg::find_project_id(c, project);
  if (!project_id) return std::nullopt;
  TestResults out;
  std::int64_t test_id = 0;
  {
    static const std::string sql = "SELECT " + std::string(kTestRowColumns) + ", t.id" + std::string(kTestRowJoins) +
                                   " WHERE t.project_id = $1 AND t.name = $2";
    const PgResult r = c.exec(sql, PgParams().integer(*project_id).text(test), "reading the test");
    if (r.rows() == 0) return std::nullopt;
    out.test = read_test_row(r, 0);
    test_id = r.integer(0, 5);
  }
  const PgResult r = c.exec(
      "SELECT * FROM ("
      "  SELECT c.client_id, c.seq, r.verdict, r.duration, r.flaky, r.runs"
      "    FROM cycles c JOIN results r ON r.cycle_id = c.id AND r.test_id = $2"
      "   WHERE c.project_id = $1 ORDER BY c.seq DESC LIMIT $3"
      ") newest ORDER BY seq ASC",
      PgParams().integer(*project_id).integer(test_id).integer(static_cast<std::int64_t>(limit)),
      "reading the test's results");
  for (int i = 0; i < r.rows(); ++i) {
    TestResultRow row;
    row.cycle = std::string(r.text(i, 0));
    row.seq = static_cast<std::uint64_t>(r.integer(i, 1));
    row.verdict = verdict_from_column(r.text(i, 2));
    row.duration = r.real(i, 3);
    row.flaky = r.integer(i, 4) != 0;
    row.runs = static_cast<std::uint32_t>(r.integer(i, 5));
    out.results.push_back(std::move(row));
  }
  snapshot.commit();
  return out;
}

std::optional<std::vector<FlakyTestRow>> PostgresStore::flaky_tests(std::string_view project,
                                                                    std::uint64_t window) const {
  auto lease = queries_.acquire();
  pg::PgConnection& c = *lease;
  PgTransaction snapshot(c, PgTransactionMode::snapshot);
  const auto project_id = pg::find_project_id(c, project);
  if (!project_id) return std::nullopt;
  const std::uint64_t newest = last_seq(c, *project_id);
  const auto after = static_cast<std::int64_t>(newest > window ? newest - window : 0);
  std::map<std::int64_t, FlakyTestRow> by_test;
  {
    const PgResult r = c.exec(
        "SELECT r.test_id, c.client_id, c.seq FROM cycles c JOIN results r ON r.cycle_id = c.id"
        " WHERE c.project_id = $1 AND c.seq > $2 AND r.flaky = 1",
        PgParams().integer(*project_id).integer(after), "reading flaky results");
    for (int i = 0; i < r.rows(); ++i) {
      FlakyEvidence e;
      e.cycle = std::string(r.text(i, 1));
      e.seq = static_cast<std::uint64_t>(r.integer(i, 2));
      by_test[r.integer(i, 0)].evidence.push_back(std::move(e));
    }
  }
  {
    const PgResult r = c.exec(
        "SELECT d.test_id, c.client_id, c.seq, c.revision, o.client_id"
        "  FROM cycles c JOIN revision_disagreements d ON d.cycle_id = c.id JOIN cycles o ON o.id = d.other_cycle_id"
        " WHERE c.project_id = $1 AND c.seq > $2",
        PgParams().integer(*project_id).integer(after), "reading revision disagreements");
    for (int i = 0; i < r.rows(); ++i) {
      FlakyEvidence e;
      e.cycle = std::string(r.text(i, 1));
      e.seq = static_cast<std::uint64_t>(r.integer(i, 2));
      if (!r.is_null(i, 3)) e.revision = std::string(r.text(i, 3));
      e.other_cycle = std::string(r.text(i, 4));
      by_test[r.integer(i, 0)].evidence.push_back(std::move(e));
    }
  }
  std::vector<FlakyTestRow> rows;
  if (by_test.empty()) return rows;
  for (auto& [test_id, row] : by_test) {
    // As in SQLite: the current count minus the count before the first result in the window, else
    // (rows without runs_before) the results in the window counted.
    const PgResult first = c.exec(
        "SELECT r.runs_before, f.runs FROM cycles c JOIN results r ON r.cycle_id = c.id AND r.test_id = $2"
        "  JOIN test_histories f ON f.test_id = $2"
        " WHERE c.project_id = $1 AND c.seq > $3 ORDER BY c.seq LIMIT 1",
        PgParams().integer(*project_id).integer(test_id).integer(after), "reading a flaky test's runs");
    if (first.rows() > 0 && !first.is_null(0, 0)) {
      const auto before = first.integer(0, 0), now = first.integer(0, 1);
      row.runs = now > before ? static_cast<std::uint64_t>(now - before) : 0;
    } else {
      const PgResult count = c.exec(
          "SELECT count(*) FROM cycles c JOIN results r ON r.cycle_id = c.id AND r.test_id = $2"
          " WHERE c.project_id = $1 AND c.seq > $3 AND r.verdict <> 'skipped'",
          PgParams().integer(*project_id).integer(test_id).integer(after), "counting a flaky test's runs");
      row.runs = static_cast<std::uint64_t>(count.integer(0, 0));
    }
    const PgResult name = c.exec("SELECT name FROM tests WHERE id = $1", PgParams().integer(test_id), "naming a test");
    if (name.rows() > 0) row.test = std::string(name.text(0, 0));
  }
  rows.reserve(by_test.size());
  for (auto& [test_id, row] : by_test) {
    std::stable_sort(row.evidence.begin(), row.evidence.end(),
                     [](const FlakyEvidence& a, const FlakyEvidence& b) { return a.seq < b.seq; });
    rows.push_back(std::move(row));
  }
  std::sort(rows.begin(), rows.end(), [](const FlakyTestRow& a, const FlakyTestRow& b) { return a.test < b.test; });
  snapshot.commit();
  return rows;
}

std::optional<RetainedHistory> PostgresStore::for_each_retained_cycle(
    std::string_view project, const std::function<void(const CycleResults&)>& each) const {
  auto lease = queries_.acquire();
  pg::PgConnection& c = *lease;
  PgTransaction snapshot(c, PgTransactionMode::snapshot);
  const auto project_id = pg::find_project_id(c, project);
  if (!project_id) return std::nullopt;
  RetainedHistory history;
  {
    const PgResult r = c.exec("SELECT version FROM models WHERE project_id = $1", PgParams().integer(*project_id),
                              "reading the model version");
    if (r.rows() > 0) history.model_version = static_cast<std::uint64_t>(r.integer(0, 0));
  }
  // The cycles first, then each one's results: one cycle's rows in memory at a time.
  const PgResult cycles = c.exec(
      "SELECT id, client_id, seq, content_hash, tests, failures, model_version, created_at, changed_files"
      "  FROM cycles WHERE project_id = $1 ORDER BY seq",
      PgParams().integer(*project_id), "listing the cycles");
  for (int i = 0; i < cycles.rows(); ++i) {
    const PgResult r = c.exec(
        "SELECT t.name, r.verdict, r.duration, r.flaky, r.runs FROM results r JOIN tests t ON t.id = r.test_id"
        " WHERE r.cycle_id = $1 ORDER BY t.name COLLATE \"C\"",
        PgParams().integer(cycles.integer(i, 0)), "reading a cycle's results");
    if (r.rows() == 0) {
      ++history.cycles_without_results;
      continue;
    }
    CycleResults current;
    current.cycle.project = std::string(project);
    current.cycle.cycle_id = std::string(cycles.text(i, 1));
    current.cycle.seq = static_cast<std::uint64_t>(cycles.integer(i, 2));
    current.cycle.content_hash = std::string(cycles.text(i, 3));
    current.cycle.tests = static_cast<std::uint32_t>(cycles.integer(i, 4));
    current.cycle.failures = static_cast<std::uint32_t>(cycles.integer(i, 5));
    current.cycle.model_version = static_cast<std::uint64_t>(cycles.integer(i, 6));
    current.cycle.created_at_ms = cycles.integer(i, 7);
    if (!cycles.is_null(i, 8)) {
      current.changed_files =
          file_list_from_column(cycles.text(i, 8), "changed files of cycle '" + current.cycle.cycle_id + "'");
    }
    current.results.reserve(static_cast<std::size_t>(r.rows()));
    for (int k = 0; k < r.rows(); ++k) current.results.push_back(read_result(r, k, 0));
    each(current);
  }
  snapshot.commit();
  return history;
}

}  // namespace qprio::store
