// SqliteStore's writes other than a cycle's commit (sqlite_commit.cpp): a served order, a project's
// deletion. Each one transaction on the writer connection, under the writer mutex.
#include <string>

#include "server/store/file_list.h"
#include "server/store/shared_statements.h"
#include "server/store/sqlite/cycle_row.h"
#include "server/store/sqlite/sqlite_store.h"
#include "server/store/sqlite/transaction.h"
#include "server/store/unix_time.h"

namespace qprio::store {

namespace {

[[noreturn]] void invalid(const std::string& message) { throw StoreError(StoreErrorKind::invalid_argument, message); }

}  // namespace

void SqliteStore::save_served_order(std::string_view project, std::string_view client_id, std::span<const std::string> order,
                                    std::uint64_t model_version, std::span<const std::string> changed_files) {
  if (project.empty()) invalid("project name is empty");
  if (client_id.empty()) invalid("cycle id is empty");
  const std::string order_json = served_order_column(order, client_id);
  const std::optional<std::string> files_json =
      file_list_column(changed_files, "changed files of the served order for cycle '" + std::string(client_id) + "'");
  const std::int64_t now = unix_time_ms();
  std::lock_guard lock(writer_mutex_);
  Transaction transaction(writer_);
  const std::int64_t project_id = ensure_project_row(writer_, project, now);
  {
    static const std::string sql = upsert_served_order_sql(SqlDialect::sqlite);
    auto s = writer_.cached(sql);
    s->bind_int(1, project_id)
        .bind_text(2, client_id)
        .bind_text(3, order_json)
        .bind_int(4, static_cast<std::int64_t>(model_version))
        .bind_int(5, now)
        .bind_optional_text(6, files_json);
    s->run();
  }
  transaction.commit();
}

bool SqliteStore::delete_project(std::string_view project) {
  std::lock_guard lock(writer_mutex_);
  Transaction transaction(writer_);
  const auto project_id = find_project_id(writer_, project);
  if (!project_id) return false;
  {
    auto s = writer_.cached("DELETE FROM projects WHERE id = ?1");
    s->bind_int(1, *project_id);
    s->run();
  }
  // Forgotten before the commit: should the commit fail, the ids would only be looked up again.
  test_ids_.forget(*project_id);
  transaction.commit();
  return true;
}

}  // namespace qprio::store
