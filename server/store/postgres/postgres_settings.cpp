// PostgresStore's project settings and the read behind subsets (a confidence target, GET .../subsets):
// the detection points of the newest failing evaluated cycles that ran everything (PostgreSQL schema 6),
// by the partial index cycles_failing (PostgreSQL schema 4), in one REPEATABLE READ snapshot.
#include <chrono>
#include <string>

#include "server/store/postgres/pg_rows.h"
#include "server/store/postgres/postgres_store.h"
#include "server/store/share_list.h"

namespace qprio::store {

using pg::PgParams;
using pg::PgResult;
using pg::PgTransaction;
using pg::PgTransactionMode;

std::optional<std::vector<SubsetCycle>> PostgresStore::subset_cycles(std::string_view project,
                                                                     std::size_t limit) const {
  auto lease = queries_.acquire();
  pg::PgConnection& c = *lease;
  PgTransaction snapshot(c, PgTransactionMode::snapshot);
  const auto project_id = pg::find_project_id(c, project);
  if (!project_id) return std::nullopt;
  const PgResult r = c.exec(
      "SELECT c.client_id, d.cycle_seconds, d.qprio"
      "  FROM cycles c JOIN cycle_detections d ON d.cycle_id = c.id"
       " WHERE c.project_id = $1 AND c.failures > 0 AND d.ran_everything AND d.qprio <> '[]'"
      " ORDER BY c.seq DESC LIMIT $2",
      PgParams().integer(*project_id).integer(static_cast<std::int64_t>(limit)), "reading the subset cycles");
  std::vector<SubsetCycle> rows;
  rows.reserve(static_cast<std::size_t>(r.rows()));
  for (int i = 0; i < r.rows(); ++i) {
    SubsetCycle row;
    row.cycle_seconds = r.real(i, 1);
    row.detections = parse_share_list(r.text(i, 2), r.text(i, 0));
    rows.push_back(std::move(row));
  }
  snapshot.commit();
  return rows;
}

std::optional<ProjectSettings> PostgresStore::project_settings(std::string_view project) const {
  auto lease = queries_.acquire();
  pg::PgConnection& c = *lease;
  PgTransaction snapshot(c, PgTransactionMode::snapshot);
  const auto project_id = pg::find_project_id(c, project);
  if (!project_id) return std::nullopt;
  ProjectSettings settings;
  const PgResult r = c.exec("SELECT full_every FROM project_settings WHERE project_id = $1",
                            PgParams().integer(*project_id), "reading the project settings");
  if (r.rows() > 0) settings.full_every = static_cast<std::uint64_t>(r.integer(0, 0));
  snapshot.commit();
  return settings;
}

void PostgresStore::save_project_settings(std::string_view project, const ProjectSettings& settings) {
  if (project.empty()) throw StoreError(StoreErrorKind::invalid_argument, "project name is empty");
  const std::int64_t now =
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  auto c = queries_.acquire();
  PgTransaction transaction(*c, PgTransactionMode::write);
  c->exec("INSERT INTO projects (name, created_at) VALUES ($1, $2) ON CONFLICT (name) DO NOTHING",
          PgParams().text(project).integer(now), "creating the project");
  const std::int64_t project_id = *pg::find_project_id(*c, project);
  if (settings.full_every) {
    c->exec(
        "INSERT INTO project_settings (project_id, full_every, updated_at) VALUES ($1, $2, $3)"
        " ON CONFLICT (project_id) DO UPDATE SET full_every = excluded.full_every, updated_at = excluded.updated_at",
        PgParams().integer(project_id).integer(static_cast<std::int64_t>(*settings.full_every)).integer(now),
        "writing the project settings");
  }
  transaction.commit();
}

}  // namespace qprio::store
