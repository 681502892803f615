// SqliteStore's project settings and the read behind subsets (a confidence target, GET .../subsets): the
// detection points of the newest failing evaluated cycles that ran everything (schema 11), walked back by
// the partial index cycles_failing (schema 9) so passing cycles in between cost nothing; failing cycles
// that ran a subset are skipped by their detection row, read by primary key.
#include <mutex>
#include <string>

#include "server/store/share_list.h"
#include "server/store/shared_statements.h"
#include "server/store/sqlite/cycle_row.h"
#include "server/store/sqlite/sqlite_store.h"
#include "server/store/sqlite/transaction.h"
#include "server/store/unix_time.h"

namespace qprio::store {

std::optional<std::vector<SubsetCycle>> SqliteStore::subset_cycles(std::string_view project, std::size_t limit) const {
  auto reader = readers_.acquire();
  Transaction snapshot(*reader, TransactionMode::deferred);
  const auto project_id = find_project_id(*reader, project);
  if (!project_id) return std::nullopt;
  // "failures > 0" in the WHERE lets SQLite walk the partial index cycles_failing backwards.
  auto s = reader->cached(
      "SELECT c.client_id, d.cycle_seconds, d.qprio"
      "  FROM cycles c INDEXED BY cycles_failing JOIN cycle_detections d ON d.cycle_id = c.id"
       " WHERE c.project_id = ?1 AND c.failures > 0 AND d.ran_everything = 1 AND d.qprio <> '[]'"
      " ORDER BY c.seq DESC LIMIT ?2");
  s->bind_int(1, *project_id).bind_int(2, static_cast<std::int64_t>(limit));
  std::vector<SubsetCycle> rows;
  rows.reserve(std::min<std::size_t>(limit, 1024));
  while (s->step()) {
    SubsetCycle row;
    row.cycle_seconds = s->column_double(1);
    row.detections = parse_share_list(s->column_text(2), s->column_text(0));
    rows.push_back(std::move(row));
  }
  return rows;
}

std::optional<ProjectSettings> SqliteStore::project_settings(std::string_view project) const {
  auto reader = readers_.acquire();
  Transaction snapshot(*reader, TransactionMode::deferred);
  const auto project_id = find_project_id(*reader, project);
  if (!project_id) return std::nullopt;
  ProjectSettings settings;
  auto s = reader->cached("SELECT full_every FROM project_settings WHERE project_id = ?1");
  s->bind_int(1, *project_id);
  if (s->step()) settings.full_every = static_cast<std::uint64_t>(s->column_int(0));
  return settings;
}

void SqliteStore::save_project_settings(std::string_view project, const ProjectSettings& settings) {
  if (project.empty()) throw StoreError(StoreErrorKind::invalid_argument, "project name is empty");
  std::lock_guard lock(writer_mutex_);
  Transaction transaction(writer_);
  const std::int64_t now = unix_time_ms();
  const std::int64_t project_id = ensure_project_row(writer_, project, now);
  if (settings.full_every) {
    static const std::string sql = upsert_project_settings_sql(SqlDialect::sqlite);
    auto s = writer_.cached(sql);
    s->bind_int(1, project_id).bind_int(2, static_cast<std::int64_t>(*settings.full_every)).bind_int(3, now);
    s->run();
  }
  transaction.commit();
}

}  // namespace qprio::store
