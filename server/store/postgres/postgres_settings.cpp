// PostgresStore's project settings and the read behind subsets (a confidence target, GET .../subsets):
// the detection points of the newest failing evaluated cycles that ran everything (PostgreSQL schema 6),
// by the partial index cycles_failing (PostgreSQL schema 4), in one snapshot (pg_snapshot.h).
// Thread-safe as PostgresStore.
#include <string>

#include "server/store/postgres/pg_rows.h"
#include "server/store/postgres/pg_snapshot.h"
#include "server/store/postgres/postgres_store.h"
#include "server/store/share_list.h"
#include "server/store/shared_statements.h"
#include "server/store/unix_time.h"

namespace qprio::store {

using pg::PgConnection;
using pg::PgParams;
using pg::PgResult;

std::optional<std::vector<SubsetCycle>> PostgresStore::subset_cycles(std::string_view project,
                                                                     std::size_t limit) const {
  return pg::read_project(queries_, project, [&](PgConnection& c, std::int64_t project_id) {
    const PgResult r = c.exec(
        "SELECT c.client_id, d.cycle_seconds, d.qprio"
        "  FROM cycles c JOIN cycle_detections d ON d.cycle_id = c.id"
        " WHERE c.project_id = $1 AND c.failures > 0 AND d.ran_everything AND d.qprio <> '[]'"
        " ORDER BY c.seq DESC LIMIT $2",
        PgParams().integer(project_id).integer(static_cast<std::int64_t>(limit)), "reading the subset cycles");
    std::vector<SubsetCycle> rows;
    rows.reserve(static_cast<std::size_t>(r.rows()));
    for (int i = 0; i < r.rows(); ++i) {
      SubsetCycle row;
      row.cycle_seconds = r.real(i, 1);
      row.detections = parse_share_list(r.text(i, 2), r.text(i, 0));
      rows.push_back(std::move(row));
    }
    return std::optional<std::vector<SubsetCycle>>(std::move(rows));
  });
}

std::optional<ProjectSettings> PostgresStore::project_settings(std::string_view project) const {
  return pg::read_project(queries_, project, [&](PgConnection& c, std::int64_t project_id) {
    ProjectSettings settings;
    const PgResult r = c.exec("SELECT full_every FROM project_settings WHERE project_id = $1",
                              PgParams().integer(project_id), "reading the project settings");
    if (r.rows() > 0) settings.full_every = static_cast<std::uint64_t>(r.integer(0, 0));
    return std::optional<ProjectSettings>(settings);
  });
}

void PostgresStore::save_project_settings(std::string_view project, const ProjectSettings& settings) {
  if (project.empty()) throw StoreError(StoreErrorKind::invalid_argument, "project name is empty");
  const std::int64_t now = unix_time_ms();
  auto c = queries_.acquire();
  pg::PgTransaction transaction(*c, pg::PgTransactionMode::write);
  const std::int64_t project_id = pg::ensure_project_row(*c, project, now);
  if (settings.full_every) {
    static const std::string sql = upsert_project_settings_sql(SqlDialect::postgres);
    c->exec(sql, PgParams().integer(project_id).integer(static_cast<std::int64_t>(*settings.full_every)).integer(now),
            "writing the project settings");
  }
  transaction.commit();
}

}  // namespace qprio::store
