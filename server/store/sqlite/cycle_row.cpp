#include "server/store/sqlite/cycle_row.h"

#include <string>

#include "server/store/evaluation_columns.h"
#include "server/store/shared_statements.h"
#include "server/store/verdict_text.h"

namespace qprio::store {

Evaluation read_evaluation(const Statement& s, int first) {
  Evaluation e;
  e.apfd = s.column_optional_double(first);
  e.apfdc = s.column_optional_double(first + 1);
  e.nrpa = s.column_optional_double(first + 2);
  e.source = source_from_column(s.column_text(first + 3));
  e.first_failure_seconds = s.column_optional_double(first + 4);
  if (!s.is_null(first + 5)) {
    BaselineEvaluation b;
    b.name = std::string(s.column_text(first + 5));
    b.scores.apfd = s.column_optional_double(first + 6);
    b.scores.apfdc = s.column_optional_double(first + 7);
    b.scores.nrpa = s.column_optional_double(first + 8);
    b.scores.first_failure_seconds = s.column_optional_double(first + 9);
    e.baseline = std::move(b);
  }
  if (!s.is_null(first + 10)) e.change_moved_order = s.column_int(first + 10) != 0;
  return e;
}

ProjectCounts read_counts(const Statement& s) {
  ProjectCounts counts;
  counts.project = std::string(s.column_text(0));
  counts.cycles = static_cast<std::uint64_t>(s.column_int(1));
  counts.tests = static_cast<std::uint64_t>(s.column_int(2));
  counts.failures = static_cast<std::uint64_t>(s.column_int(3));
  counts.model_version = static_cast<std::uint64_t>(s.column_int(4));
  if (!s.is_null(5)) counts.last_cycle = std::string(s.column_text(5));
  return counts;
}

std::optional<std::int64_t> find_project_id(Connection& connection, std::string_view project) {
  auto s = connection.cached("SELECT id FROM projects WHERE name = ?1");
  s->bind_text(1, project);
  if (!s->step()) return std::nullopt;
  return s->column_int(0);
}

CachedProject ensure_project(Connection& connection, std::string_view project, std::int64_t now) {
  {
    static const std::string sql = insert_project_sql(SqlDialect::sqlite);
    auto insert = connection.cached(sql);
    insert->bind_text(1, project).bind_int(2, now);
    insert->run();
  }
  auto s = connection.cached("SELECT id, created_at FROM projects WHERE name = ?1");
  s->bind_text(1, project);
  s->step();
  return CachedProject{s->column_int(0), s->column_int(1)};
}

std::int64_t ensure_project_row(Connection& connection, std::string_view project, std::int64_t now) {
  return ensure_project(connection, project, now).id;
}

std::uint64_t newest_seq(Connection& connection, std::int64_t project_id) {
  auto s = connection.cached("SELECT COALESCE(MAX(seq), 0) FROM cycles WHERE project_id = ?1");
  s->bind_int(1, project_id);
  s->step();
  return static_cast<std::uint64_t>(s->column_int(0));
}

std::optional<StoredCycle> find_cycle_row(Connection& connection, std::int64_t project_id, std::string_view project,
                                          std::string_view client_id) {
  static const std::string sql =
      "SELECT c.seq, c.content_hash, c.tests, c.failures, c.model_version, c.created_at,"
      "       e.cycle_id IS NOT NULL, " + std::string(kEvaluationColumns) +
      "  FROM cycles c LEFT JOIN evaluations e ON e.cycle_id = c.id"
      " WHERE c.project_id = ?1 AND c.client_id = ?2";
  auto s = connection.cached(sql);
  s->bind_int(1, project_id).bind_text(2, client_id);
  if (!s->step()) return std::nullopt;
  StoredCycle cycle;
  cycle.project = std::string(project);
  cycle.client_id = std::string(client_id);
  cycle.seq = static_cast<std::uint64_t>(s->column_int(0));
  cycle.content_hash = std::string(s->column_text(1));
  cycle.tests = static_cast<std::uint32_t>(s->column_int(2));
  cycle.failures = static_cast<std::uint32_t>(s->column_int(3));
  cycle.model_version = static_cast<std::uint64_t>(s->column_int(4));
  cycle.created_at_ms = s->column_int(5);
  if (s->column_int(6) != 0) cycle.evaluation = read_evaluation(*s, 7);
  return cycle;
}

}  // namespace qprio::store
