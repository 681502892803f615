// SqliteStore's reads of projects, cycles, served orders and model state: each on a pooled reader
// connection, multi-statement reads inside one read transaction so they see a single committed snapshot.
#include <string>

#include "server/store/evaluation_columns.h"
#include "server/store/file_list.h"
#include "server/store/project_overview.h"
#include "server/store/sqlite/cycle_row.h"
#include "server/store/sqlite/sqlite_store.h"
#include "server/store/sqlite/transaction.h"
#include "server/store/verdict_text.h"

namespace qprio::store {

namespace {

Blob blob_of(std::span<const std::uint8_t> bytes) { return Blob(bytes.begin(), bytes.end()); }

}  // namespace

bool SqliteStore::project_exists(std::string_view project) const {
  auto reader = readers_.acquire();
  return find_project_id(*reader, project).has_value();
}

std::optional<std::uint64_t> SqliteStore::model_version(std::string_view project) const {
  auto reader = readers_.acquire();
  auto s = reader->cached(
      "SELECT COALESCE(m.version, 0) FROM projects p LEFT JOIN models m ON m.project_id = p.id WHERE p.name = ?1");
  s->bind_text(1, project);
  if (!s->step()) return std::nullopt;
  return static_cast<std::uint64_t>(s->column_int(0));
}

std::optional<CycleResults> SqliteStore::cycle_results(std::string_view project, std::string_view client_id) const {
  auto reader = readers_.acquire();
  Transaction snapshot(*reader, TransactionMode::deferred);
  const auto project_id = find_project_id(*reader, project);
  if (!project_id) return std::nullopt;
  auto cycle = find_cycle_row(*reader, *project_id, project, client_id);
  if (!cycle) return std::nullopt;
  CycleResults out;
  out.cycle = std::move(*cycle);
  out.results.reserve(out.cycle.tests);
  auto s = reader->cached(
      "SELECT t.name, r.verdict, r.duration, r.flaky, r.runs"
      "  FROM results r JOIN cycles c ON c.id = r.cycle_id JOIN tests t ON t.id = r.test_id"
      " WHERE c.project_id = ?1 AND c.client_id = ?2 ORDER BY t.name");
  s->bind_int(1, *project_id).bind_text(2, client_id);
  while (s->step()) {
    ResultRecord r;
    r.test = std::string(s->column_text(0));
    r.verdict = verdict_from_column(s->column_text(1));
    r.duration = s->column_double(2);
    r.flaky = s->column_int(3) != 0;
    r.runs = static_cast<std::uint32_t>(s->column_int(4));
    out.results.push_back(std::move(r));
  }
  // Every commit writes one result per test, so a cycle with tests but no results was pruned.
  out.results_pruned = out.results.empty() && out.cycle.tests > 0;
  {
    auto f = reader->cached(
        "SELECT changed_files, executed_order, revision FROM cycles WHERE project_id = ?1 AND client_id = ?2");
    f->bind_int(1, *project_id).bind_text(2, client_id);
    if (f->step()) {
      if (!f->is_null(0)) {
        out.changed_files = file_list_from_column(f->column_text(0), "changed files of cycle '" + std::string(client_id) + "'");
      }
      if (!f->is_null(1)) {
        out.executed_order = file_list_from_column(f->column_text(1), "executed order of cycle '" + std::string(client_id) + "'");
      }
      if (!f->is_null(2)) out.revision = std::string(f->column_text(2));
    }
  }
  return out;
}

std::optional<ServedOrder> SqliteStore::find_served_order(std::string_view project, std::string_view client_id) const {
  auto reader = readers_.acquire();
  auto s = reader->cached(
      "SELECT s.test_order, s.model_version, s.created_at, s.changed_files"
      "  FROM served_orders s JOIN projects p ON p.id = s.project_id WHERE p.name = ?1 AND s.client_id = ?2");
  s->bind_text(1, project).bind_text(2, client_id);
  if (!s->step()) return std::nullopt;
  ServedOrder served;
  served.order = served_order_from_column(s->column_text(0), project, client_id);
  served.model_version = static_cast<std::uint64_t>(s->column_int(1));
  served.created_at_ms = s->column_int(2);
  if (!s->is_null(3)) {
    served.changed_files = file_list_from_column(
        s->column_text(3), "changed files of the served order for cycle '" + std::string(client_id) + "'");
  }
  return served;
}

std::optional<PendingChange> SqliteStore::pending_change(std::string_view project) const {
  auto reader = readers_.acquire();
  Transaction snapshot(*reader, TransactionMode::deferred);
  const auto project_id = find_project_id(*reader, project);
  if (!project_id) return std::nullopt;
  PendingChange pending;
  {
    // The newest served id first, its files after: the sort carries no order text and no file list.
    auto s = reader->cached(
        "SELECT s.client_id FROM served_orders s WHERE s.project_id = ?1"
        "   AND NOT EXISTS (SELECT 1 FROM cycles c WHERE c.project_id = s.project_id AND c.client_id = s.client_id)"
        " ORDER BY s.created_at DESC, s.client_id DESC LIMIT 1");
    s->bind_int(1, *project_id);
    if (!s->step()) return std::nullopt;
    pending.cycle = std::string(s->column_text(0));
  }
  auto s = reader->cached("SELECT changed_files FROM served_orders WHERE project_id = ?1 AND client_id = ?2");
  s->bind_int(1, *project_id).bind_text(2, pending.cycle);
  if (s->step() && !s->is_null(0)) {
    pending.changed_files =
        file_list_from_column(s->column_text(0), "changed files of the served order for cycle '" + pending.cycle + "'");
  }
  return pending;
}

std::optional<ProjectState> SqliteStore::load_project_state(std::string_view project) const {
  auto reader = readers_.acquire();
  Transaction snapshot(*reader, TransactionMode::deferred);
  const auto project_id = find_project_id(*reader, project);
  if (!project_id) return std::nullopt;
  ProjectState state;
  {
    auto s = reader->cached(
        "SELECT m.version, k.model_blob, m.hyperparameters, m.cycles_seen, e.evidence, e.seq, k.version, k.seq"
        "  FROM models m LEFT JOIN model_checkpoints k ON k.project_id = m.project_id"
        "  LEFT JOIN change_evidence e ON e.project_id = m.project_id WHERE m.project_id = ?1");
    s->bind_int(1, *project_id);
    if (s->step()) {
      ModelRecord model;
      model.version = static_cast<std::uint64_t>(s->column_int(0));
      // Without a checkpoint row the blob stays empty: it fails to decode, and the loader repairs.
      if (!s->is_null(1)) model.model_blob = blob_of(s->column_blob(1));
      model.hyperparameters = std::string(s->column_text(2));
      model.cycles_seen = static_cast<std::uint64_t>(s->column_int(3));
      if (!s->is_null(4)) model.change_evidence = blob_of(s->column_blob(4));
      if (!s->is_null(5)) model.change_evidence_seq = static_cast<std::uint64_t>(s->column_int(5));
      if (!s->is_null(6)) model.checkpoint_version = static_cast<std::uint64_t>(s->column_int(6));
      if (!s->is_null(7)) model.checkpoint_seq = static_cast<std::uint64_t>(s->column_int(7));
      state.cycles_seen = model.cycles_seen;
      state.model = std::move(model);
    }
  }
  {
    auto s = reader->cached(
        "SELECT t.name, f.history, f.runs, f.last_verdict, f.expected_duration, f.last_seen_seq, f.model_id"
        "  FROM tests t JOIN test_histories f ON f.test_id = t.id WHERE t.project_id = ?1"
        // In the prioritizer's id order (schema 8), which restore keeps: the change evidence is keyed by it.
        " ORDER BY f.model_id, t.name");
    s->bind_int(1, *project_id);
    while (s->step()) {
      TestHistoryRecord f;
      f.test = std::string(s->column_text(0));
      f.history = blob_of(s->column_blob(1));
      f.runs = static_cast<std::uint64_t>(s->column_int(2));
      if (!s->is_null(3)) f.last_verdict = verdict_from_column(s->column_text(3));
      f.expected_duration = s->column_double(4);
      f.last_seen_seq = static_cast<std::uint64_t>(s->column_int(5));
      f.model_id = static_cast<std::uint64_t>(s->column_int(6));
      state.histories.push_back(std::move(f));
    }
  }
  state.last_seq = newest_seq(*reader, *project_id);
  {
    // What the cycles after the evidence checkpoint taught it (schema 8), replayed onto it by the loader.
    auto s = reader->cached(
        "SELECT seq, changed_files, change_failures FROM cycles"
        " WHERE project_id = ?1 AND seq > ?2 AND changed_files IS NOT NULL ORDER BY seq");
    s->bind_int(1, *project_id).bind_int(2, static_cast<std::int64_t>(state.model ? state.model->change_evidence_seq : 0));
    while (s->step()) {
      ChangeLogEntry entry;
      entry.seq = static_cast<std::uint64_t>(s->column_int(0));
      const std::string what = "cycle " + std::to_string(entry.seq) + " of project '" + std::string(project) + "'";
      entry.changed_files = file_list_from_column(s->column_text(1), "changed files of " + what);
      if (!s->is_null(2)) entry.failures = id_list_from_column(s->column_text(2), "change failures of " + what);
      state.change_log.push_back(std::move(entry));
    }
  }
  if (state.model) {
    // What the cycles after the model checkpoint changed (schema 12), applied onto it by the loader.
    auto s = reader->cached("SELECT seq, model_version, model_delta FROM cycles WHERE project_id = ?1 AND seq > ?2 ORDER BY seq");
    s->bind_int(1, *project_id).bind_int(2, static_cast<std::int64_t>(state.model->checkpoint_seq));
    while (s->step()) {
      ModelDeltaEntry entry;
      entry.seq = static_cast<std::uint64_t>(s->column_int(0));
      entry.model_version = static_cast<std::uint64_t>(s->column_int(1));
      if (!s->is_null(2)) entry.delta = blob_of(s->column_blob(2));
      state.model_log.push_back(std::move(entry));
    }
  }
  return state;
}

std::vector<std::string> SqliteStore::recent_tests(std::string_view project, std::uint64_t n_cycles) const {
  auto reader = readers_.acquire();
  Transaction snapshot(*reader, TransactionMode::deferred);
  std::vector<std::string> names;
  const auto project_id = find_project_id(*reader, project);
  if (!project_id || n_cycles == 0) return names;
  const std::uint64_t newest = newest_seq(*reader, *project_id);
  const std::uint64_t after = newest > n_cycles ? newest - n_cycles : 0;
  // Last seen: the larger of the tests row's and the history row's (schema 7).
  auto s = reader->cached(
      "SELECT t.name FROM tests t LEFT JOIN test_histories f ON f.test_id = t.id"
      " WHERE t.project_id = ?1 AND max(t.last_seen_seq, coalesce(f.seen_seq, 0)) > ?2 ORDER BY t.name");
  s->bind_int(1, *project_id).bind_int(2, static_cast<std::int64_t>(after));
  while (s->step()) names.emplace_back(s->column_text(0));
  return names;
}

std::vector<ProjectCounts> SqliteStore::list_projects() const {
  auto reader = readers_.acquire();
  static const std::string sql = list_projects_sql(SqlDialect::sqlite);
  auto s = reader->cached(sql);
  std::vector<ProjectCounts> projects;
  while (s->step()) projects.push_back(read_counts(*s));
  return projects;
}

std::optional<ProjectSummary> SqliteStore::project_summary(std::string_view project) const {
  auto reader = readers_.acquire();
  Transaction snapshot(*reader, TransactionMode::deferred);
  ProjectSummary summary;
  std::int64_t project_id = 0;
  {
    static const std::string sql = project_counts_sql(SqlDialect::sqlite);
    auto s = reader->cached(sql);
    s->bind_text(1, project);
    if (!s->step()) return std::nullopt;
    summary.counts = read_counts(*s);
    project_id = s->column_int(kCountsColumnCount);
  }
  {
    static const std::string sql = evaluation_means_sql(SqlDialect::sqlite);
    auto s = reader->cached(sql);
    s->bind_int(1, project_id);
    s->step();
    summary.evaluation.cycles = static_cast<std::uint64_t>(s->column_int(0));
    summary.evaluation.mean_apfd = s->column_optional_double(1);
    summary.evaluation.mean_apfdc = s->column_optional_double(2);
    summary.evaluation.mean_nrpa = s->column_optional_double(3);
    summary.evaluation.mean_baseline_apfd = s->column_optional_double(4);
    summary.evaluation.mean_baseline_apfdc = s->column_optional_double(5);
    summary.evaluation.mean_baseline_nrpa = s->column_optional_double(6);
  }
  return summary;
}

std::optional<std::vector<CycleEvaluation>> SqliteStore::evaluations(std::string_view project, std::size_t limit) const {
  auto reader = readers_.acquire();
  Transaction snapshot(*reader, TransactionMode::deferred);
  const auto project_id = find_project_id(*reader, project);
  if (!project_id) return std::nullopt;
  std::vector<CycleEvaluation> rows;
  static const std::string sql =
      "SELECT * FROM ("
      "  SELECT c.seq, c.client_id, c.tests, c.failures, " + std::string(kEvaluationColumns) +
      "    FROM cycles c JOIN evaluations e ON e.cycle_id = c.id"
      "   WHERE c.project_id = ?1 ORDER BY c.seq DESC LIMIT ?2"
      ") ORDER BY seq ASC";
  auto s = reader->cached(sql);
  s->bind_int(1, *project_id).bind_int(2, static_cast<std::int64_t>(limit));
  while (s->step()) {
    CycleEvaluation row;
    row.cycle = std::string(s->column_text(1));
    row.tests = static_cast<std::uint32_t>(s->column_int(2));
    row.failures = static_cast<std::uint32_t>(s->column_int(3));
    row.evaluation = read_evaluation(*s, 4);
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace qprio::store
