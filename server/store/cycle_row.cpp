#include "server/store/cycle_row.h"

#include <string>

#include "server/store/verdict_text.h"

namespace qprio::store {

std::optional<std::int64_t> find_project_id(Connection& connection, std::string_view project) {
  auto s = connection.cached("SELECT id FROM projects WHERE name = ?1");
  s->bind_text(1, project);
  if (!s->step()) return std::nullopt;
  return s->column_int(0);
}

std::optional<StoredCycle> find_cycle_row(Connection& connection, std::int64_t project_id, std::string_view project,
                                          std::string_view cycle_id) {
  auto s = connection.cached(
      "SELECT c.seq, c.content_hash, c.tests, c.failures, c.model_version, c.created_at,"
      "       e.cycle_id IS NOT NULL, e.apfd, e.apfdc, e.nrpa, e.source"
      "  FROM cycles c LEFT JOIN evaluations e ON e.cycle_id = c.id"
      " WHERE c.project_id = ?1 AND c.client_id = ?2");
  s->bind_int(1, project_id).bind_text(2, cycle_id);
  if (!s->step()) return std::nullopt;
  StoredCycle cycle;
  cycle.project = std::string(project);
  cycle.cycle_id = std::string(cycle_id);
  cycle.seq = static_cast<std::uint64_t>(s->column_int(0));
  cycle.content_hash = std::string(s->column_text(1));
  cycle.tests = static_cast<std::uint32_t>(s->column_int(2));
  cycle.failures = static_cast<std::uint32_t>(s->column_int(3));
  cycle.model_version = static_cast<std::uint64_t>(s->column_int(4));
  cycle.created_at_ms = s->column_int(5);
  if (s->column_int(6) != 0) {
    Evaluation e;
    if (!s->is_null(7)) e.apfd = s->column_double(7);
    if (!s->is_null(8)) e.apfdc = s->column_double(8);
    if (!s->is_null(9)) e.nrpa = s->column_double(9);
    e.source = source_from_column(s->column_text(10));
    cycle.evaluation = e;
  }
  return cycle;
}

}  // namespace qprio::store
