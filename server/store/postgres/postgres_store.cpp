// PostgresStore's construction, its writes other than a cycle's commit (postgres_commit.cpp), the
// cross-replica project locks, and the health reads. Thread-safe as PostgresStore: each call borrows its
// own pooled connection.
#include "server/store/postgres/postgres_store.h"

#include <string>

#include "server/store/file_list.h"
#include "server/store/postgres/pg_migrate.h"
#include "server/store/postgres/pg_rows.h"
#include "server/store/shared_statements.h"
#include "server/store/unix_time.h"

namespace qprio::store {

using pg::PgParams;
using pg::PgResult;
using pg::PgTransaction;
using pg::PgTransactionMode;

namespace {

// The class of the two-key advisory locks of projects ('qpri', as SQLite's application_id); the
// second key is hashtext(project). Two projects that share a hash only take turns.
constexpr std::int64_t kProjectLockClass = 0x71707269;

[[noreturn]] void invalid(const std::string& message) { throw StoreError(StoreErrorKind::invalid_argument, message); }

class AdvisoryProjectLock final : public ProjectLock::Held {
 public:
  AdvisoryProjectLock(pg::PgPool::Lease lease, std::string project)
      : lease_(std::move(lease)), project_(std::move(project)) {
    lease_->exec("SELECT pg_advisory_lock($1, hashtext($2))", PgParams().integer(kProjectLockClass).text(project_),
                 "waiting for the project's write lock");
  }
  ~AdvisoryProjectLock() override {
    try {
      if (lease_->healthy()) {
        lease_->exec("SELECT pg_advisory_unlock($1, hashtext($2))",
                     PgParams().integer(kProjectLockClass).text(project_));
      }
    } catch (...) {
      // A lost session has released its locks already.
    }
  }

 private:
  pg::PgPool::Lease lease_;
  std::string project_;
};

}  // namespace

PostgresStore::PostgresStore(const std::string& uri, StoreOptions options)
    : queries_(uri, options.readers + 2, options.busy_timeout),
      locks_(uri, options.lock_connections, options.busy_timeout),
      test_ids_(options.test_id_cache_bytes) {
  auto lease = queries_.acquire();
  pg::migrate_postgres(*lease);
}

void PostgresStore::save_served_order(std::string_view project, std::string_view client_id,
                                      std::span<const std::string> order, std::uint64_t model_version,
                                      std::span<const std::string> changed_files) {
  if (project.empty()) invalid("project name is empty");
  if (client_id.empty()) invalid("cycle id is empty");
  const std::string order_json = served_order_column(order, client_id);
  const std::optional<std::string> files_json =
      file_list_column(changed_files, "changed files of the served order for cycle '" + std::string(client_id) + "'");
  const std::int64_t now = unix_time_ms();
  auto c = queries_.acquire();
  PgTransaction transaction(*c, PgTransactionMode::write);
  const std::int64_t project_id = pg::ensure_project_row(*c, project, now);
  static const std::string sql = upsert_served_order_sql(SqlDialect::postgres);
  c->exec(sql,
          PgParams()
              .integer(project_id)
              .text(client_id)
              .text(order_json)
              .integer(static_cast<std::int64_t>(model_version))
              .integer(now)
              .optional_text(files_json),
          "writing the served order");
  transaction.commit();
}

bool PostgresStore::delete_project(std::string_view project) {
  auto c = queries_.acquire();
  PgTransaction transaction(*c, PgTransactionMode::write);
  // results have no foreign key to cycles (schema/postgres/001_initial.sql): they go first, then the
  // project cascades to everything else.
  c->exec(
      "DELETE FROM results WHERE cycle_id IN (SELECT c.id FROM cycles c JOIN projects p ON p.id = c.project_id"
      " WHERE p.name = $1)",
      PgParams().text(project), "deleting the project's results");
  const PgResult r =
      c->exec("DELETE FROM projects WHERE name = $1 RETURNING id", PgParams().text(project), "deleting the project");
  // Forgotten before the commit: should the commit fail, the ids would only be looked up again.
  if (r.rows() > 0) test_ids_.forget(r.integer(0, 0));
  transaction.commit();
  return r.rows() > 0;
}

ProjectLock PostgresStore::lock_project(std::string_view project) {
  return ProjectLock(std::make_unique<AdvisoryProjectLock>(locks_.acquire(), std::string(project)));
}

void PostgresStore::ping() const {
  auto c = queries_.acquire();
  c->exec("SELECT 1", {}, "pinging the database");
}

DatabaseSize PostgresStore::database_size() const {
  auto c = queries_.acquire();
  DatabaseSize size;
  size.main_bytes = static_cast<std::uint64_t>(
      c->exec("SELECT pg_database_size(current_database())", {}, "reading the database size").integer(0, 0));
  return size;
}

}  // namespace qprio::store
