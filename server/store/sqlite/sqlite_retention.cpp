// SqliteStore's retention: raw results of old cycles removed in small transactions on the writer
// connection, so a request's commit never waits behind a long delete.
#include <string>

#include "server/store/sqlite/cycle_row.h"
#include "server/store/sqlite/sqlite_store.h"
#include "server/store/sqlite/transaction.h"

namespace qprio::store {

std::vector<std::string> SqliteStore::project_names() const {
  auto reader = readers_.acquire();
  auto s = reader->cached("SELECT name FROM projects ORDER BY name");
  std::vector<std::string> names;
  while (s->step()) names.emplace_back(s->column_text(0));
  return names;
}

PruneStep SqliteStore::prune_results(std::string_view project, std::uint64_t retain_cycles, std::uint64_t after_seq,
                               std::size_t max_rows, std::size_t max_cycles) {
  if (retain_cycles == 0) throw StoreError(StoreErrorKind::invalid_argument, "retain_cycles must be at least 1");
  PruneStep step;
  step.through_seq = after_seq;
  std::lock_guard lock(writer_mutex_);
  Transaction transaction(writer_);
  const auto project_id = find_project_id(writer_, project);
  if (!project_id) return step;
  step.project_id = *project_id;
  const std::uint64_t newest = newest_seq(writer_, *project_id);
  if (newest <= retain_cycles) return step;
  const std::uint64_t last_to_prune = newest - retain_cycles;
  if (last_to_prune <= after_seq) {
    step.through_seq = last_to_prune;
    return step;
  }
  // The (project_id, seq) index walks the old cycles in order; each delete is a range of the
  // results primary key (cycle_id, test_id), so a cycle already pruned costs one seek.
  auto cycles = writer_.cached(
      "SELECT id, seq FROM cycles WHERE project_id = ?1 AND seq > ?2 AND seq <= ?3 ORDER BY seq LIMIT ?4");
  cycles->bind_int(1, *project_id)
      .bind_int(2, static_cast<std::int64_t>(after_seq))
      .bind_int(3, static_cast<std::int64_t>(last_to_prune))
      .bind_int(4, static_cast<std::int64_t>(max_cycles));
  auto remove = writer_.cached("DELETE FROM results WHERE cycle_id = ?1");
  while (cycles->step()) {
    remove->bind_int(1, cycles->column_int(0));
    remove->run();
    remove->reset();
    const auto deleted = static_cast<std::uint64_t>(writer_.changes());
    step.rows += deleted;
    if (deleted > 0) ++step.cycles;
    step.through_seq = static_cast<std::uint64_t>(cycles->column_int(1));
    if (step.rows >= max_rows) break;
  }
  cycles->reset();
  transaction.commit();
  step.done = step.through_seq >= last_to_prune;
  return step;
}

}  // namespace qprio::store
