// PostgresStore's reads of projects, cycles, served orders and model state: each on a pooled
// connection; those of several statements inside one snapshot (pg_snapshot.h), so they see a single
// committed state as SQLite's do. Thread-safe as PostgresStore.
#include <string>

#include "server/store/evaluation_columns.h"
#include "server/store/file_list.h"
#include "server/store/postgres/pg_rows.h"
#include "server/store/postgres/pg_snapshot.h"
#include "server/store/postgres/postgres_store.h"
#include "server/store/project_overview.h"
#include "server/store/verdict_text.h"

namespace qprio::store {

using pg::PgConnection;
using pg::PgParams;
using pg::PgResult;

namespace {

// The cycle's changed files, executed order and revision into `out`.
void read_cycle_lists(PgConnection& c, std::int64_t project_id, std::string_view client_id, CycleResults& out) {
  const PgResult files =
      c.exec("SELECT changed_files, executed_order, revision FROM cycles WHERE project_id = $1 AND client_id = $2",
             PgParams().integer(project_id).text(client_id), "reading the changed files");
  if (files.rows() == 0) return;
  if (!files.is_null(0, 0)) {
    out.changed_files = file_list_from_column(files.text(0, 0), "changed files of cycle '" + std::string(client_id) + "'");
  }
  if (!files.is_null(0, 1)) {
    out.executed_order = file_list_from_column(files.text(0, 1), "executed order of cycle '" + std::string(client_id) + "'");
  }
  if (!files.is_null(0, 2)) out.revision = std::string(files.text(0, 2));
}

std::optional<ModelRecord> read_model(PgConnection& c, std::int64_t project_id) {
  const PgResult r = c.exec(
      "SELECT m.version, k.model_blob, m.hyperparameters, m.cycles_seen, e.evidence, e.seq, k.version, k.seq"
      "  FROM models m LEFT JOIN model_checkpoints k ON k.project_id = m.project_id"
      "  LEFT JOIN change_evidence e ON e.project_id = m.project_id WHERE m.project_id = $1",
      PgParams().integer(project_id), "reading the model");
  if (r.rows() == 0) return std::nullopt;
  ModelRecord model;
  model.version = static_cast<std::uint64_t>(r.integer(0, 0));
  // Without a checkpoint row the blob stays empty: it fails to decode, and the loader repairs.
  if (!r.is_null(0, 1)) model.model_blob = r.bytes(0, 1);
  model.hyperparameters = std::string(r.text(0, 2));
  model.cycles_seen = static_cast<std::uint64_t>(r.integer(0, 3));
  if (!r.is_null(0, 4)) model.change_evidence = r.bytes(0, 4);
  if (!r.is_null(0, 5)) model.change_evidence_seq = static_cast<std::uint64_t>(r.integer(0, 5));
  if (!r.is_null(0, 6)) model.checkpoint_version = static_cast<std::uint64_t>(r.integer(0, 6));
  if (!r.is_null(0, 7)) model.checkpoint_seq = static_cast<std::uint64_t>(r.integer(0, 7));
  return model;
}

// What the cycles after the model checkpoint (`after`) changed in the model (schema 7), applied onto it
// by the loader.
std::vector<ModelDeltaEntry> read_model_log(PgConnection& c, std::int64_t project_id, std::uint64_t after) {
  const PgResult r = c.exec("SELECT seq, model_version, model_delta FROM cycles WHERE project_id = $1 AND seq > $2 ORDER BY seq",
                            PgParams().integer(project_id).integer(static_cast<std::int64_t>(after)),
                            "reading the model log");
  std::vector<ModelDeltaEntry> log;
  log.reserve(static_cast<std::size_t>(r.rows()));
  for (int i = 0; i < r.rows(); ++i) {
    ModelDeltaEntry entry;
    entry.seq = static_cast<std::uint64_t>(r.integer(i, 0));
    entry.model_version = static_cast<std::uint64_t>(r.integer(i, 1));
    if (!r.is_null(i, 2)) entry.delta = r.bytes(i, 2);
    log.push_back(std::move(entry));
  }
  return log;
}

std::vector<TestHistoryRecord> read_histories(PgConnection& c, std::int64_t project_id) {
  const PgResult r = c.exec(
      "SELECT t.name, f.history, f.runs, f.last_verdict, f.expected_duration, f.last_seen_seq, f.model_id"
      "  FROM tests t JOIN test_histories f ON f.test_id = t.id WHERE t.project_id = $1"
      // In the prioritizer's id order (schema 3), which restore keeps: the change evidence is keyed by it.
      " ORDER BY f.model_id, t.name COLLATE \"C\"",
      PgParams().integer(project_id), "reading the histories");
  std::vector<TestHistoryRecord> histories;
  histories.reserve(static_cast<std::size_t>(r.rows()));
  for (int i = 0; i < r.rows(); ++i) {
    TestHistoryRecord f;
    f.test = std::string(r.text(i, 0));
    f.history = r.bytes(i, 1);
    f.runs = static_cast<std::uint64_t>(r.integer(i, 2));
    if (!r.is_null(i, 3)) f.last_verdict = verdict_from_column(r.text(i, 3));
    f.expected_duration = r.real(i, 4);
    f.last_seen_seq = static_cast<std::uint64_t>(r.integer(i, 5));
    f.model_id = static_cast<std::uint64_t>(r.integer(i, 6));
    histories.push_back(std::move(f));
  }
  return histories;
}

// What the cycles after the evidence checkpoint (`after`) taught it (schema 3), replayed onto it by the
// loader.
std::vector<ChangeLogEntry> read_change_log(PgConnection& c, std::int64_t project_id, std::uint64_t after,
                                            std::string_view project) {
  const PgResult r = c.exec(
      "SELECT seq, changed_files, change_failures FROM cycles"
      " WHERE project_id = $1 AND seq > $2 AND changed_files IS NOT NULL ORDER BY seq",
      PgParams().integer(project_id).integer(static_cast<std::int64_t>(after)), "reading the change log");
  std::vector<ChangeLogEntry> log;
  log.reserve(static_cast<std::size_t>(r.rows()));
  for (int i = 0; i < r.rows(); ++i) {
    ChangeLogEntry entry;
    entry.seq = static_cast<std::uint64_t>(r.integer(i, 0));
    const std::string what = "cycle " + std::to_string(entry.seq) + " of project '" + std::string(project) + "'";
    entry.changed_files = file_list_from_column(r.text(i, 1), "changed files of " + what);
    if (!r.is_null(i, 2)) entry.failures = id_list_from_column(r.text(i, 2), "change failures of " + what);
    log.push_back(std::move(entry));
  }
  return log;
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

std::optional<CycleResults> PostgresStore::cycle_results(std::string_view project, std::string_view client_id) const {
  return pg::read_project(queries_, project, [&](PgConnection& c, std::int64_t project_id) -> std::optional<CycleResults> {
    auto cycle = pg::find_cycle_row(c, project_id, project, client_id);
    if (!cycle) return std::nullopt;
    CycleResults out;
    out.cycle = std::move(*cycle);
    const PgResult r = c.exec(
        "SELECT t.name, r.verdict, r.duration, r.flaky, r.runs"
        "  FROM results r JOIN cycles c ON c.id = r.cycle_id JOIN tests t ON t.id = r.test_id"
        " WHERE c.project_id = $1 AND c.client_id = $2 ORDER BY t.name COLLATE \"C\"",
        PgParams().integer(project_id).text(client_id), "reading the results");
    out.results.reserve(static_cast<std::size_t>(r.rows()));
    for (int i = 0; i < r.rows(); ++i) out.results.push_back(pg::read_result(r, i, 0));
    // Every commit writes one result per test, so a cycle with tests but no results was pruned.
    out.results_pruned = out.results.empty() && out.cycle.tests > 0;
    read_cycle_lists(c, project_id, client_id, out);
    return out;
  });
}

std::optional<ServedOrder> PostgresStore::find_served_order(std::string_view project, std::string_view client_id) const {
  auto c = queries_.acquire();
  const PgResult r = c->exec(
      "SELECT s.test_order, s.model_version, s.created_at, s.changed_files"
      "  FROM served_orders s JOIN projects p ON p.id = s.project_id WHERE p.name = $1 AND s.client_id = $2",
      PgParams().text(project).text(client_id), "reading the served order");
  if (r.rows() == 0) return std::nullopt;
  ServedOrder served;
  served.order = served_order_from_column(r.text(0, 0), project, client_id);
  served.model_version = static_cast<std::uint64_t>(r.integer(0, 1));
  served.created_at_ms = r.integer(0, 2);
  if (!r.is_null(0, 3)) {
    served.changed_files =
        file_list_from_column(r.text(0, 3), "changed files of the served order for cycle '" + std::string(client_id) + "'");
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
  return pg::read_project(queries_, project, [&](PgConnection& c, std::int64_t project_id) {
    ProjectState state;
    state.model = read_model(c, project_id);
    if (state.model) state.cycles_seen = state.model->cycles_seen;
    state.histories = read_histories(c, project_id);
    state.change_log = read_change_log(c, project_id, state.model ? state.model->change_evidence_seq : 0, project);
    if (state.model) state.model_log = read_model_log(c, project_id, state.model->checkpoint_seq);
    state.last_seq = pg::newest_seq(c, project_id);
    return std::optional<ProjectState>(std::move(state));
  });
}

std::vector<std::string> PostgresStore::recent_tests(std::string_view project, std::uint64_t n_cycles) const {
  if (n_cycles == 0) return {};
  return pg::read_project(queries_, project, [&](PgConnection& c, std::int64_t project_id) {
    const std::uint64_t newest = pg::newest_seq(c, project_id);
    const std::uint64_t after = newest > n_cycles ? newest - n_cycles : 0;
    const PgResult r = c.exec(
        "SELECT t.name FROM tests t LEFT JOIN test_histories f ON f.test_id = t.id"
        " WHERE t.project_id = $1 AND GREATEST(t.last_seen_seq, COALESCE(f.seen_seq, 0)) > $2"
        " ORDER BY t.name COLLATE \"C\"",
        PgParams().integer(project_id).integer(static_cast<std::int64_t>(after)), "reading the recent tests");
    std::vector<std::string> names;
    names.reserve(static_cast<std::size_t>(r.rows()));
    for (int i = 0; i < r.rows(); ++i) names.emplace_back(r.text(i, 0));
    return names;
  });
}

std::vector<ProjectCounts> PostgresStore::list_projects() const {
  static const std::string sql = list_projects_sql(SqlDialect::postgres);
  auto c = queries_.acquire();
  const PgResult r = c->exec(sql, {}, "listing projects");
  std::vector<ProjectCounts> projects;
  for (int i = 0; i < r.rows(); ++i) projects.push_back(pg::read_counts(r, i));
  return projects;
}

std::optional<ProjectSummary> PostgresStore::project_summary(std::string_view project) const {
  static const std::string counts_sql = project_counts_sql(SqlDialect::postgres);
  static const std::string means_sql = evaluation_means_sql(SqlDialect::postgres);
  return pg::in_snapshot(queries_, [&](PgConnection& c) -> std::optional<ProjectSummary> {
    ProjectSummary summary;
    std::int64_t project_id = 0;
    {
      const PgResult r = c.exec(counts_sql, PgParams().text(project), "reading the project");
      if (r.rows() == 0) return std::nullopt;
      summary.counts = pg::read_counts(r, 0);
      project_id = r.integer(0, kCountsColumnCount);
    }
    const PgResult r = c.exec(means_sql, PgParams().integer(project_id), "reading the evaluation means");
    summary.evaluation.cycles = static_cast<std::uint64_t>(r.integer(0, 0));
    summary.evaluation.mean_apfd = r.optional_real(0, 1);
    summary.evaluation.mean_apfdc = r.optional_real(0, 2);
    summary.evaluation.mean_nrpa = r.optional_real(0, 3);
    summary.evaluation.mean_baseline_apfd = r.optional_real(0, 4);
    summary.evaluation.mean_baseline_apfdc = r.optional_real(0, 5);
    summary.evaluation.mean_baseline_nrpa = r.optional_real(0, 6);
    return summary;
  });
}

std::optional<std::vector<CycleEvaluation>> PostgresStore::evaluations(std::string_view project,
                                                                       std::size_t limit) const {
  static const std::string sql =
      "SELECT * FROM ("
      "  SELECT c.seq, c.client_id, c.tests, c.failures, " + std::string(kEvaluationColumns) +
      "    FROM cycles c JOIN evaluations e ON e.cycle_id = c.id"
      "   WHERE c.project_id = $1 ORDER BY c.seq DESC LIMIT $2"
      ") newest ORDER BY seq ASC";
  return pg::read_project(queries_, project, [&](PgConnection& c, std::int64_t project_id) {
    const PgResult r = c.exec(sql, PgParams().integer(project_id).integer(static_cast<std::int64_t>(limit)),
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
    return std::optional<std::vector<CycleEvaluation>>(std::move(rows));
  });
}

}  // namespace qprio::store
