// PostgresStore::commit_cycle: one READ COMMITTED transaction in two round trips (libpq pipeline mode)
// on a pooled connection. The first locks the project's row and, seeing what the previous holder of the
// lock committed, checks the cycle id and the model version; the second writes every row of the cycle
// and commits (pg_cycle_rows.h). A cycle of a revision reads the revision's earlier results in the second
// instead, and a third writes its revision disagreements and commits. Thread-safe as PostgresStore: each
// call uses its own connection.
#include <string>
#include <vector>

#include "server/store/cycle_commit.h"
#include "server/store/cycle_test_ids.h"
#include "server/store/postgres/pg_cycle_rows.h"
#include "server/store/postgres/pg_rows.h"
#include "server/store/postgres/postgres_store.h"
#include "server/store/shared_statements.h"
#include "server/store/unix_time.h"

namespace qprio::store {

using pg::PgParams;
using pg::PgResult;
using pg::PgStatement;

namespace {

// What the first round trip found under the project's row lock.
struct LockedProject {
  CachedProject project;                // its id and created_at
  std::optional<StoredCycle> existing;  // the cycle, when its id is already stored
  std::uint64_t model_version = 0;      // the committed model's (0: none)
  std::int64_t seq = 0;                 // the number the new cycle gets
};

// The project (created on first use) and its row lock, then the duplicate check, the model version and
// the next sequence number. The lock is FOR NO KEY UPDATE, so other transactions' foreign-key checks on
// the row do not wait; every commit of the project, from any replica, passes it one at a time.
LockedProject lock_project_for_commit(pg::PgConnection& c, const NewCycle& cycle, std::int64_t now) {
  static const std::string insert_project = insert_project_sql(SqlDialect::postgres);
  std::vector<PgStatement> head;
  head.push_back({insert_project, PgParams().text(cycle.project).integer(now), "creating the project"});
  head.push_back({"SELECT id, created_at FROM projects WHERE name = $1 FOR NO KEY UPDATE",
                  PgParams().text(cycle.project), "locking the project"});
  head.push_back({pg::kFindCycleByProjectName, PgParams().text(cycle.project).text(cycle.client_id), "finding the cycle"});
  head.push_back({"SELECT COALESCE((SELECT m.version FROM models m WHERE m.project_id = p.id), 0),"
                  "       (SELECT COALESCE(MAX(c.seq), 0) + 1 FROM cycles c WHERE c.project_id = p.id)"
                  "  FROM projects p WHERE p.name = $1",
                  PgParams().text(cycle.project), "numbering the cycle"});
  const std::vector<PgResult> found = c.exec_pipeline(head);
  LockedProject locked;
  locked.project = CachedProject{found[1].integer(0, 0), found[1].integer(0, 1)};
  locked.existing = pg::read_cycle_row(found[2], cycle.project, cycle.client_id);
  locked.model_version = static_cast<std::uint64_t>(found[3].integer(0, 0));
  locked.seq = found[3].integer(0, 1);
  return locked;
}

// The statements' answers against the cycle: every result written. Unreachable in practice (a test named
// twice fails the statement itself); kept as the invariant.
void check_results_written(const NewCycle& cycle, const CycleTestIds& ids, const pg::PgCycleStatements& rows,
                           const std::vector<PgResult>& written) {
  const std::size_t by_name = cycle.results.size() - ids.cached_results();
  if ((rows.results_by_id && written[*rows.results_by_id].affected() != static_cast<std::int64_t>(ids.cached_results())) ||
      (rows.results_by_name && written[*rows.results_by_name].rows() != static_cast<int>(by_name))) {
    throw StoreError(StoreErrorKind::constraint, "cycle '" + cycle.client_id + "': " + std::to_string(cycle.results.size()) +
                                                     " results but not as many rows written");
  }
}

}  // namespace

CommitOutcome PostgresStore::commit_cycle(const NewCycle& cycle) {
  // Built before the transaction starts: no row lock is held meanwhile.
  const CycleColumns columns = prepare_cycle_columns(cycle);
  const Blob history_blobs = pg::concatenated_histories(cycle);
  const std::int64_t now = unix_time_ms();

  auto lease = queries_.acquire();
  pg::PgConnection& c = *lease;
  pg::PgTransaction transaction(c, pg::PgTransactionMode::write);
  LockedProject locked = lock_project_for_commit(c, cycle, now);
  if (locked.existing) return CommitOutcome{false, std::move(*locked.existing)};
  check_model_version(cycle, locked.model_version);

  CycleTestIds ids(test_ids_, locked.project, cycle);
  ids.assign_histories();
  const pg::PgCycleKey key{locked.project.id, locked.seq, now};
  const pg::PgCycleStatements rows = pg::cycle_statements(cycle, columns, ids, history_blobs, key);
  const std::vector<PgResult> written = c.exec_pipeline(rows.statements);
  check_results_written(cycle, ids, rows, written);
  if (rows.results_by_name) {
    const PgResult& resolved = written[*rows.results_by_name];
    for (int i = 0; i < resolved.rows(); ++i) ids.resolve_result_by_name(resolved.text(i, 1), resolved.integer(i, 0));
  }
  if (rows.earlier_results) {
    const auto rule = pg::decide_revision_disagreements(cycle, ids, written[*rows.earlier_results]);
    c.exec_pipeline(pg::revision_statements(rule.found(), key));
  }
  // A COMMIT of a transaction that failed is a ROLLBACK; none did (exec_pipeline threw), so it committed.
  transaction.committed_in_pipeline();
  ids.remember_committed();  // committed: the ids the statement resolved may be trusted by the next commits
  return committed_outcome(cycle, static_cast<std::uint64_t>(locked.seq), now);
}

}  // namespace qprio::store
