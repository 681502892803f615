// Store's side of repairing a project whose model or history blob cannot be decoded: the raw
// results it still holds, read in one snapshot, and the rebuilt model and histories written back in
// one transaction.
#include <string>

#include "server/store/file_list.h"
#include "server/store/sqlite/cycle_row.h"
#include "server/store/sqlite/model_rows.h"
#include "server/store/sqlite/sqlite_store.h"
#include "server/store/sqlite/transaction.h"
#include "server/store/unix_time.h"
#include "server/store/verdict_text.h"

namespace qprio::store {

std::optional<RetainedHistory> SqliteStore::for_each_retained_cycle(
    std::string_view project, const std::function<void(const CycleResults&)>& each) const {
  auto reader = readers_.acquire();
  Transaction snapshot(*reader, TransactionMode::deferred);
  const auto project_id = find_project_id(*reader, project);
  if (!project_id) return std::nullopt;
  RetainedHistory history;
  {
    auto s = reader->cached("SELECT version FROM models WHERE project_id = ?1");
    s->bind_int(1, *project_id);
    if (s->step()) history.model_version = static_cast<std::uint64_t>(s->column_int(0));
  }
  // One pass over the project's cycles and their results, in seq order, one cycle held at a time.
  auto s = reader->cached(
      "SELECT c.client_id, c.seq, c.content_hash, c.tests, c.failures, c.model_version, c.created_at,"
      "       t.name, r.verdict, r.duration, r.flaky, r.runs"
      "  FROM cycles c LEFT JOIN results r ON r.cycle_id = c.id LEFT JOIN tests t ON t.id = r.test_id"
      " WHERE c.project_id = ?1 ORDER BY c.seq, t.name");
  s->bind_int(1, *project_id);
  // A cycle's changed files (schema 8) read once per cycle, not repeated on each of its result rows.
  auto files = reader->cached("SELECT changed_files FROM cycles WHERE project_id = ?1 AND seq = ?2");
  CycleResults current;
  bool have_current = false;
  const auto flush = [&] {
    if (!have_current) return;
    if (current.results.empty()) {
      ++history.cycles_without_results;
    } else {
      each(current);
    }
    have_current = false;
  };
  while (s->step()) {
    const auto seq = static_cast<std::uint64_t>(s->column_int(1));
    if (!have_current || current.cycle.seq != seq) {
      flush();
      current = CycleResults{};
      current.cycle.project = std::string(project);
      current.cycle.client_id = std::string(s->column_text(0));
      current.cycle.seq = seq;
      current.cycle.content_hash = std::string(s->column_text(2));
      current.cycle.tests = static_cast<std::uint32_t>(s->column_int(3));
      current.cycle.failures = static_cast<std::uint32_t>(s->column_int(4));
      current.cycle.model_version = static_cast<std::uint64_t>(s->column_int(5));
      current.cycle.created_at_ms = s->column_int(6);
      files->bind_int(1, *project_id).bind_int(2, static_cast<std::int64_t>(seq));
      if (files->step() && !files->is_null(0)) {
        current.changed_files = file_list_from_column(files->column_text(0), "changed files of cycle '" +
                                                                                 current.cycle.client_id + "'");
      }
      files->reset();
      have_current = true;
    }
    if (s->is_null(7)) continue;  // a cycle without results (LEFT JOIN)
    ResultRecord r;
    r.test = std::string(s->column_text(7));
    r.verdict = verdict_from_column(s->column_text(8));
    r.duration = s->column_double(9);
    r.flaky = s->column_int(10) != 0;
    r.runs = static_cast<std::uint32_t>(s->column_int(11));
    current.results.push_back(std::move(r));
  }
  flush();
  return history;
}

namespace {

// Each history row's seen_seq (schema 7) goes back to its tests row first: the rows are replaced next,
// and the tests row then keeps the last-seen cycle.
void keep_last_seen_in_tests(Connection& writer, std::int64_t project_id) {
  auto s = writer.cached(
      "UPDATE tests SET last_seen_seq = (SELECT f.seen_seq FROM test_histories f WHERE f.test_id = tests.id)"
      " WHERE project_id = ?1 AND last_seen_seq < (SELECT f.seen_seq FROM test_histories f WHERE f.test_id = tests.id)");
  s->bind_int(1, project_id);
  s->run();
}

void delete_histories(Connection& writer, std::int64_t project_id) {
  auto s = writer.cached("DELETE FROM test_histories WHERE test_id IN (SELECT id FROM tests WHERE project_id = ?1)");
  s->bind_int(1, project_id);
  s->run();
}

void insert_rebuilt_histories(Connection& writer, std::int64_t project_id, std::string_view project,
                              const std::vector<TestHistoryRecord>& histories, std::int64_t now) {
  auto find_test = writer.cached("SELECT id FROM tests WHERE project_id = ?1 AND name = ?2");
  auto insert = writer.cached(
      "INSERT INTO test_histories (test_id, history, runs, last_verdict, last_seen_seq, expected_duration, updated_at,"
      " model_id) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)");
  for (const auto& h : histories) {
    find_test->bind_int(1, project_id).bind_text(2, h.test);
    if (!find_test->step()) {
      throw StoreError(StoreErrorKind::invalid_argument, "rebuilt history names test '" + h.test + "', which project '" +
                                                             std::string(project) + "' does not have");
    }
    const std::int64_t test_id = find_test->column_int(0);
    find_test->reset();
    insert->bind_int(1, test_id)
        .bind_blob(2, h.history)
        .bind_int(3, static_cast<std::int64_t>(h.runs))
        .bind_optional_text(4, h.last_verdict ? std::optional<std::string_view>(verdict_column(*h.last_verdict))
                                              : std::nullopt)
        .bind_int(5, static_cast<std::int64_t>(h.last_seen_seq))
        .bind_double(6, h.expected_duration)
        .bind_int(7, now)
        .bind_int(8, static_cast<std::int64_t>(h.model_id));
    insert->run();
    insert->reset();
  }
}

}  // namespace

bool SqliteStore::replace_model_and_histories(std::string_view project, std::uint64_t expected_version,
                                              const ModelRecord& model, const std::vector<TestHistoryRecord>& histories) {
  const std::int64_t now = unix_time_ms();
  std::lock_guard lock(writer_mutex_);
  Transaction transaction(writer_);
  const auto project_id = find_project_id(writer_, project);
  if (!project_id) return false;
  if (stored_model_version(writer_, *project_id) != expected_version) return false;
  keep_last_seen_in_tests(writer_, *project_id);
  delete_histories(writer_, *project_id);
  insert_rebuilt_histories(writer_, *project_id, project, histories, now);
  upsert_model_row(writer_, *project_id, model, now);
  // The model's checkpoint and the evidence replaced as given, the evidence also by none (the stored
  // blob may be the undecodable one being repaired), as of the newest cycle: the rebuilt model learned
  // every retained cycle, so no older cycle's delta or log (whose test ids were the old model's) is
  // replayed onto it; the deltas it supersedes are cleared.
  const auto newest = static_cast<std::int64_t>(newest_seq(writer_, *project_id));
  write_model_checkpoint(writer_, *project_id, model, newest, now);
  upsert_change_evidence(writer_, *project_id, model.change_evidence, newest, now);
  transaction.commit();
  return true;
}

}  // namespace qprio::store
