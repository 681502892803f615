// Store's writes: each one transaction on the writer connection, under the writer mutex.
#include <chrono>
#include <string>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/store/sqlite/cycle_row.h"
#include "server/store/cycle_validation.h"
#include "server/store/file_list.h"
#include "server/store/history_positions.h"
#include "server/store/sqlite/sqlite_store.h"
#include "server/store/test_id_cache.h"
#include "server/store/sqlite/transaction.h"
#include "server/store/verdict_text.h"

namespace qprio::store {

namespace {

std::int64_t now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

[[noreturn]] void invalid(const std::string& message) { throw StoreError(StoreErrorKind::invalid_argument, message); }

std::int64_t ensure_project_row(Connection& writer, std::string_view project, std::int64_t now) {
  {
    auto insert = writer.cached("INSERT INTO projects (name, created_at) VALUES (?1, ?2) ON CONFLICT (name) DO NOTHING");
    insert->bind_text(1, project).bind_int(2, now);
    insert->run();
  }
  return *find_project_id(writer, project);
}

std::int64_t project_created_at(Connection& writer, std::int64_t project_id) {
  auto s = writer.cached("SELECT created_at FROM projects WHERE id = ?1");
  s->bind_int(1, project_id);
  s->step();
  return s->column_int(0);
}

// Earlier cycles of the same revision consulted per commit: reruns of one commit are a handful; the bound
// keeps a revision posted thousands of times from making each commit read thousands of cycles.
constexpr int kRevisionCyclesCompared = 20;

// For each test of this cycle that passed where an earlier cycle of the same revision failed it (or the
// other way round), one row naming the newest such cycle: the same code gave both verdicts.
void record_revision_disagreements(Connection& writer, std::int64_t project_id, std::int64_t cycle_row,
                                   const std::string& revision, const NewCycle& cycle,
                                   const std::unordered_map<std::string_view, std::int64_t>& test_ids) {
  std::vector<std::int64_t> earlier;
  {
    auto s = writer.cached(
        "SELECT id FROM cycles WHERE project_id = ?1 AND revision = ?2 AND id != ?3 ORDER BY seq DESC LIMIT ?4");
    s->bind_int(1, project_id).bind_text(2, revision).bind_int(3, cycle_row).bind_int(4, kRevisionCyclesCompared);
    while (s->step()) earlier.push_back(s->column_int(0));
  }
  if (earlier.empty()) return;
  // This cycle's ran tests: test id -> failed.
  std::unordered_map<std::int64_t, bool> failed_now;
  failed_now.reserve(cycle.results.size());
  for (const auto& r : cycle.results) {
    if (r.verdict == tcp::Verdict::skipped) continue;
    if (const auto it = test_ids.find(r.test); it != test_ids.end()) failed_now.emplace(it->second, tcp::is_failure(r.verdict));
  }
  auto read = writer.cached("SELECT test_id, verdict FROM results WHERE cycle_id = ?1");
  auto insert = writer.cached(
      "INSERT INTO revision_disagreements (cycle_id, test_id, other_cycle_id) VALUES (?1, ?2, ?3)"
      " ON CONFLICT (cycle_id, test_id) DO NOTHING");
  for (const std::int64_t other : earlier) {  // newest first: the first disagreement found is kept
    read->bind_int(1, other);
    while (read->step()) {
      const auto it = failed_now.find(read->column_int(0));
      if (it == failed_now.end()) continue;
      const tcp::Verdict then = verdict_from_column(read->column_text(1));
      if (then == tcp::Verdict::skipped || tcp::is_failure(then) == it->second) continue;
      insert->bind_int(1, cycle_row).bind_int(2, it->first).bind_int(3, other);
      insert->run();
      insert->reset();
    }
    read->reset();
  }
}

// The per-test rows of a cycle are written kRowsPerInsert to a statement (multi-row VALUES), the last
// few one by one. Values the same for every row of a cycle (the cycle's id, its seq, the time) are one
// parameter shared by all rows of a statement, bound once per run: each bind was about 100 instructions.
constexpr int kRowsPerInsert = 128;
constexpr std::string_view kMarkSeen = "UPDATE tests SET last_seen_seq = ?1 WHERE id IN (";
constexpr std::string_view kInsertResult =
    "INSERT INTO results (cycle_id, test_id, verdict, duration, flaky, runs, runs_before) VALUES ";
// Per row: ?1 (the cycle row) shared, then test_id, verdict, duration, flaky, runs, runs_before.
constexpr int kResultShared = 1;
constexpr int kResultColumns = 6;
constexpr std::string_view kResultRow = "(?1, @1, @2, @3, @4, @5, @6)";
constexpr std::string_view kInsertHistory =
    "INSERT INTO test_histories (test_id, history, runs, last_verdict, last_seen_seq, expected_duration, updated_at,"
    " seen_seq, model_id) VALUES ";
// Per row: test_id, history, runs, last_verdict, ?1 (the cycle's seq), expected_duration, ?2 (now), seen_seq,
// model_id.
constexpr int kHistoryShared = 2;
constexpr int kHistoryColumns = 7;
constexpr std::string_view kHistoryRow = "(@1, @2, @3, @4, ?1, @5, ?2, @6, @7)";
constexpr std::string_view kUpsertHistory =
    " ON CONFLICT (test_id) DO UPDATE SET history = excluded.history, runs = excluded.runs,"
    "   last_verdict = excluded.last_verdict, last_seen_seq = excluded.last_seen_seq,"
    "   expected_duration = excluded.expected_duration, updated_at = excluded.updated_at,"
    "   seen_seq = max(test_histories.seen_seq, excluded.seen_seq), model_id = excluded.model_id";

// `head` followed by `rows` copies of `row`, where ?k is shared parameter k and @c the row's column c,
// numbered after the `shared` ones: "(?1, @1, @2)" x 2 -> "(?1, ?2, ?3), (?1, ?4, ?5)".
std::string rows_sql(std::string_view head, std::string_view row, int shared, int columns, int rows) {
  std::string sql(head);
  for (int r = 0; r < rows; ++r) {
    if (r > 0) sql += ", ";
    for (std::size_t i = 0; i < row.size(); ++i) {
      if (row[i] != '@') {
        sql += row[i];
        continue;
      }
      int c = 0;
      while (i + 1 < row.size() && row[i + 1] >= '0' && row[i + 1] <= '9') c = c * 10 + (row[++i] - '0');
      sql.append("?").append(std::to_string(shared + r * columns + c));
    }
  }
  return sql;
}

// Runs `batch` (kRowsPerInsert rows) over rows 0..n-1 in order while a whole batch is left, then `single`
// for the rest; bind(statement, first parameter of the row, row k) binds row k's own parameters, and
// shared(statement) the shared ones before each run.
template <class Shared, class Bind>
void insert_rows(Statement& batch, Statement& single, std::size_t n, int shared_count, int columns, Shared&& shared,
                 Bind&& bind) {
  std::size_t k = 0;
  for (; k + kRowsPerInsert <= n; k += kRowsPerInsert) {
    shared(batch);
    for (int row = 0; row < kRowsPerInsert; ++row) bind(batch, shared_count + row * columns + 1, k + static_cast<std::size_t>(row));
    batch.run();
    batch.rewind();  // every parameter is bound again before the next run
  }
  batch.reset();
  for (; k < n; ++k) {
    shared(single);
    bind(single, shared_count + 1, k);
    single.run();
    single.reset();
  }
}

void bind_optional(Statement& s, int index, const std::optional<double>& value) {
  if (value) {
    s.bind_double(index, *value);
  } else {
    s.bind_null(index);
  }
}

}  // namespace

std::int64_t SqliteStore::ensure_project(std::string_view project) {
  if (project.empty()) invalid("project name is empty");
  std::lock_guard lock(writer_mutex_);
  Transaction transaction(writer_);
  const auto id = ensure_project_row(writer_, project, now_ms());
  transaction.commit();
  return id;
}

CommitOutcome SqliteStore::commit_cycle(const NewCycle& cycle) {
  validate_new_cycle(cycle);
  // Built before the transaction: a list that cannot be written refuses the commit before it starts.
  const std::optional<std::string> changed_files =
      file_list_column(cycle.changed_files, "changed files of cycle '" + cycle.cycle_id + "'");
  const std::optional<std::string> change_failures = id_list_column(cycle.change_failures, changed_files.has_value());
  const std::optional<std::string> executed_order =
      file_list_column(cycle.executed_order, "executed order of cycle '" + cycle.cycle_id + "'");
  const std::int64_t now = now_ms();
  std::lock_guard lock(writer_mutex_);
  Transaction transaction(writer_);
  check_test_id_cache();

  const std::int64_t project_id = ensure_project_row(writer_, cycle.project, now);
  if (auto existing = find_cycle_row(writer_, project_id, cycle.project, cycle.cycle_id)) {
    return CommitOutcome{false, std::move(*existing)};
  }

  if (cycle.base_model_version) {
    std::uint64_t stored = 0;
    {
      auto s = writer_.cached("SELECT version FROM models WHERE project_id = ?1");
      s->bind_int(1, project_id);
      if (s->step()) stored = static_cast<std::uint64_t>(s->column_int(0));
    }
    if (stored != *cycle.base_model_version) {
      throw StoreError(StoreErrorKind::conflict, "project '" + cycle.project + "': the model was trained from version " +
                                                     std::to_string(*cycle.base_model_version) +
                                                     " but version " + std::to_string(stored) + " is committed");
    }
  }

  std::int64_t seq = 0;
  {
    auto s = writer_.cached("SELECT COALESCE(MAX(seq), 0) + 1 FROM cycles WHERE project_id = ?1");
    s->bind_int(1, project_id);
    s->step();
    seq = s->column_int(0);
  }

  std::int64_t cycle_row = 0;
  {
    auto s = writer_.cached(
        "INSERT INTO cycles (project_id, client_id, seq, content_hash, tests, failures, model_version, created_at,"
        " revision, changed_files, changed_file_count, change_failures, executed_order)"
        " VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13)");
    s->bind_int(1, project_id)
        .bind_text(2, cycle.cycle_id)
        .bind_int(3, seq)
        .bind_text(4, cycle.content_hash)
        .bind_int(5, cycle.tests)
        .bind_int(6, cycle.failures)
        .bind_int(7, static_cast<std::int64_t>(cycle.model.version))
        .bind_int(8, now);
    if (cycle.revision) {
      s->bind_text(9, *cycle.revision);
    } else {
      s->bind_null(9);
    }
    if (changed_files) {
      s->bind_text(10, *changed_files);
    } else {
      s->bind_null(10);
    }
    s->bind_int(11, static_cast<std::int64_t>(cycle.changed_files.size()));
    if (change_failures) {
      s->bind_text(12, *change_failures);
    } else {
      s->bind_null(12);
    }
    if (executed_order) {
      s->bind_text(13, *executed_order);
    } else {
      s->bind_null(13);
    }
    s->run();
    cycle_row = writer_.last_insert_rowid();
  }

  // Test ids of this cycle: from the cache of committed ids, else looked up (or created) by name.
  // Plain SELECT / INSERT instead of an UPSERT ... RETURNING: SQLite buffers RETURNING rows in an
  // ephemeral table per execution, which made that form about ten times slower per row.
  const CachedProject cache_key{project_id, project_created_at(writer_, project_id)};
  auto find_test = writer_.cached("SELECT id FROM tests WHERE project_id = ?1 AND name = ?2");
  auto add_test = writer_.cached(
      "INSERT INTO tests (project_id, name, first_seen_seq, last_seen_seq) VALUES (?1, ?2, ?3, ?4)");
  std::vector<std::string_view> resolved_names;  // looked up or created here: cached once committed
  std::vector<std::int64_t> resolved_ids;
  // `seen_seq` 0 keeps an existing test's last_seen_seq (a history without a result this cycle).
  const auto test_id_of = [&](std::string_view name, std::int64_t seen_seq) -> std::int64_t {
    find_test->bind_int(1, project_id).bind_text(2, name);
    const bool exists = find_test->step();
    std::int64_t id = exists ? find_test->column_int(0) : 0;
    find_test->reset();
    if (!exists) {
      add_test->bind_int(1, project_id).bind_text(2, name).bind_int(3, seq).bind_int(4, seen_seq);
      add_test->run();
      add_test->reset();
      id = writer_.last_insert_rowid();
    }
    resolved_names.push_back(name);
    resolved_ids.push_back(id);
    return id;
  };
  std::vector<std::int64_t> result_test_ids(cycle.results.size());
  {
    std::vector<std::string_view> names;
    names.reserve(cycle.results.size());
    for (const auto& r : cycle.results) names.push_back(r.test);
    if (test_ids_.find(cache_key, names, result_test_ids) < names.size()) {
      for (std::size_t k = 0; k < names.size(); ++k) {
        if (result_test_ids[k] == 0) result_test_ids[k] = test_id_of(names[k], seq);
      }
    }
  }
  // Which result each history belongs to.
  const std::vector<std::size_t> history_result = history_result_positions(cycle);
  std::vector<std::int64_t> history_test_ids(cycle.histories.size());
  {
    // A history for a test without a result in this cycle creates the test without making it "seen"
    // in this cycle.
    std::vector<std::string_view> names;
    std::vector<std::size_t> at;
    for (std::size_t k = 0; k < cycle.histories.size(); ++k) {
      if (history_result[k] != kNoResult) {
        history_test_ids[k] = result_test_ids[history_result[k]];
      } else {
        names.push_back(cycle.histories[k].test);
        at.push_back(k);
      }
    }
    std::vector<std::int64_t> ids(names.size());
    test_ids_.find(cache_key, names, ids);
    for (std::size_t i = 0; i < names.size(); ++i) history_test_ids[at[i]] = ids[i] != 0 ? ids[i] : test_id_of(names[i], 0);
  }
  {
    // A result's last-seen cycle is written with its history row (seen_seq, schema 7); only a result
    // without a history in this cycle marks its tests row, one UPDATE per kRowsPerInsert tests.
    std::vector<char> with_history(cycle.results.size(), 0);
    for (const std::size_t r : history_result) {
      if (r != kNoResult) with_history[r] = 1;
    }
    std::vector<std::int64_t> unmarked;
    for (std::size_t k = 0; k < cycle.results.size(); ++k) {
      if (!with_history[k]) unmarked.push_back(result_test_ids[k]);
    }
    if (!unmarked.empty()) {
      auto batch = writer_.cached(rows_sql(kMarkSeen, "@1", 1, 1, kRowsPerInsert).append(")"));
      auto single = writer_.cached(rows_sql(kMarkSeen, "@1", 1, 1, 1).append(")"));
      const auto shared = [&](Statement& s) { s.bind_int(1, seq); };
      const auto bind = [&](Statement& s, int at, std::size_t k) { s.bind_int(at, unmarked[k]); };
      insert_rows(*batch, *single, unmarked.size(), 1, 1, shared, bind);
    }
  }
  {
    // kRowsPerInsert rows per statement, the rest one by one: SQLite's cost per statement run (start,
    // halt, reset) was about as large as the cost of the row itself.
    auto batch = writer_.cached(rows_sql(kInsertResult, kResultRow, kResultShared, kResultColumns, kRowsPerInsert));
    auto single = writer_.cached(rows_sql(kInsertResult, kResultRow, kResultShared, kResultColumns, 1));
    const auto shared = [&](Statement& s) { s.bind_int(1, cycle_row); };
    const auto bind = [&](Statement& s, int at, std::size_t k) {
      const auto& r = cycle.results[k];
      s.bind_int(at, result_test_ids[k])
          .bind_text(at + 1, verdict_column(r.verdict))
          .bind_double(at + 2, r.duration)
          .bind_int(at + 3, r.flaky ? 1 : 0)
          .bind_int(at + 4, r.runs);
      if (r.runs_before) {
        s.bind_int(at + 5, static_cast<std::int64_t>(*r.runs_before));
      } else {
        s.bind_null(at + 5);
      }
    };
    insert_rows(*batch, *single, cycle.results.size(), kResultShared, kResultColumns, shared, bind);
  }

  if (cycle.revision) {
    std::unordered_map<std::string_view, std::int64_t> test_ids;
    test_ids.reserve(cycle.results.size());
    for (std::size_t k = 0; k < cycle.results.size(); ++k) test_ids.emplace(cycle.results[k].test, result_test_ids[k]);
    record_revision_disagreements(writer_, project_id, cycle_row, *cycle.revision, cycle, test_ids);
  }

  {
    auto batch = writer_.cached(
        rows_sql(kInsertHistory, kHistoryRow, kHistoryShared, kHistoryColumns, kRowsPerInsert).append(kUpsertHistory));
    auto single = writer_.cached(rows_sql(kInsertHistory, kHistoryRow, kHistoryShared, kHistoryColumns, 1).append(kUpsertHistory));
    const auto shared = [&](Statement& s) { s.bind_int(1, seq).bind_int(2, now); };
    const auto bind = [&](Statement& s, int at, std::size_t k) {
      const auto& f = cycle.histories[k];
      s.bind_int(at, history_test_ids[k])
          .bind_blob(at + 1, f.history)
          .bind_int(at + 2, static_cast<std::int64_t>(f.runs))
          .bind_double(at + 4, f.expected_duration)
          .bind_int(at + 5, history_result[k] != kNoResult ? seq : 0)
          .bind_int(at + 6, static_cast<std::int64_t>(f.model_id));
      if (f.last_verdict) {
        s.bind_text(at + 3, verdict_column(*f.last_verdict));
      } else {
        s.bind_null(at + 3);
      }
    };
    insert_rows(*batch, *single, cycle.histories.size(), kHistoryShared, kHistoryColumns, shared, bind);
  }

  {
    auto s = writer_.cached(
        "INSERT INTO models (project_id, version, model_blob, hyperparameters, cycles_seen, updated_at)"
        " VALUES (?1, ?2, ?3, ?4, ?5, ?6)"
        " ON CONFLICT (project_id) DO UPDATE SET version = excluded.version, model_blob = excluded.model_blob,"
        "   hyperparameters = excluded.hyperparameters, cycles_seen = excluded.cycles_seen,"
        "   updated_at = excluded.updated_at");
    s->bind_int(1, project_id)
        .bind_int(2, static_cast<std::int64_t>(cycle.model.version))
        .bind_blob(3, cycle.model.model_blob)
        .bind_text(4, cycle.model.hyperparameters)
        .bind_int(5, static_cast<std::int64_t>(cycle.model.cycles_seen))
        .bind_int(6, now);
    s->run();
  }
  if (!cycle.model.change_evidence.empty()) {
    // A checkpoint of the change evidence, as of this cycle; without one the stored checkpoint stays and
    // the cycle's change_failures carry what it taught (ModelRecord::change_evidence).
    auto s = writer_.cached(
        "INSERT INTO change_evidence (project_id, evidence, seq, updated_at) VALUES (?1, ?2, ?3, ?4)"
        " ON CONFLICT (project_id) DO UPDATE SET evidence = excluded.evidence, seq = excluded.seq,"
        "   updated_at = excluded.updated_at");
    s->bind_int(1, project_id).bind_blob(2, cycle.model.change_evidence).bind_int(3, seq).bind_int(4, now);
    s->run();
  }

  {
    auto s = writer_.cached(
        "INSERT INTO evaluations (cycle_id, apfd, apfdc, nrpa, source, first_failure_seconds, baseline, baseline_apfd,"
        " baseline_apfdc, baseline_nrpa, baseline_first_failure_seconds, change_moved_order)"
        " VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12)");
    s->bind_int(1, cycle_row);
    bind_optional(*s, 2, cycle.evaluation.apfd);
    bind_optional(*s, 3, cycle.evaluation.apfdc);
    bind_optional(*s, 4, cycle.evaluation.nrpa);
    s->bind_text(5, to_string(cycle.evaluation.source));
    bind_optional(*s, 6, cycle.evaluation.first_failure_seconds);
    const auto& baseline = cycle.evaluation.baseline;
    if (baseline) {
      s->bind_text(7, baseline->name);
    } else {
      s->bind_null(7);
    }
    const OrderScores none;
    const OrderScores& b = baseline ? baseline->scores : none;
    bind_optional(*s, 8, b.apfd);
    bind_optional(*s, 9, b.apfdc);
    bind_optional(*s, 10, b.nrpa);
    bind_optional(*s, 11, b.first_failure_seconds);
    if (cycle.evaluation.change_moved_order) {
      s->bind_int(12, *cycle.evaluation.change_moved_order ? 1 : 0);
    } else {
      s->bind_null(12);
    }
    s->run();
  }

  if (const auto& d = cycle.evaluation.detection) {
    auto s = writer_.cached(
        "INSERT INTO cycle_detections (cycle_id, cycle_seconds, qprio, baseline, optimal, ran_everything)"
        " VALUES (?1, ?2, ?3, ?4, ?5, ?6)");
    // bind_text keeps a view: the texts must live until run().
    const std::string qprio = nlohmann::json(d->qprio).dump(), baseline = nlohmann::json(d->baseline).dump(),
                      optimal = nlohmann::json(d->optimal).dump();
    s->bind_int(1, cycle_row).bind_double(2, d->cycle_seconds).bind_text(3, qprio).bind_text(4, baseline).bind_text(5, optimal);
    s->bind_int(6, d->ran_everything ? 1 : 0);
    s->run();
  }

  transaction.commit();
  // Committed: the ids this commit looked up or created may be trusted by the next ones.
  test_ids_.remember(cache_key, resolved_names, resolved_ids);

  CommitOutcome outcome;
  outcome.committed = true;
  outcome.cycle.project = cycle.project;
  outcome.cycle.cycle_id = cycle.cycle_id;
  outcome.cycle.seq = static_cast<std::uint64_t>(seq);
  outcome.cycle.content_hash = cycle.content_hash;
  outcome.cycle.tests = cycle.tests;
  outcome.cycle.failures = cycle.failures;
  outcome.cycle.model_version = cycle.model.version;
  outcome.cycle.evaluation = cycle.evaluation;
  outcome.cycle.created_at_ms = now;
  return outcome;
}

void SqliteStore::save_served_order(std::string_view project, std::string_view cycle_id, std::span<const std::string> order,
                                    std::uint64_t model_version, std::span<const std::string> changed_files) {
  if (project.empty()) invalid("project name is empty");
  if (cycle_id.empty()) invalid("cycle id is empty");
  std::string order_json;
  try {
    nlohmann::json array = nlohmann::json::array();
    for (const auto& name : order) array.push_back(name);
    order_json = array.dump();
  } catch (const nlohmann::json::exception& e) {
    invalid("served order for cycle '" + std::string(cycle_id) + "' cannot be stored: " + e.what());
  }
  const std::optional<std::string> files_json =
      file_list_column(changed_files, "changed files of the served order for cycle '" + std::string(cycle_id) + "'");
  const std::int64_t now = now_ms();
  std::lock_guard lock(writer_mutex_);
  Transaction transaction(writer_);
  const std::int64_t project_id = ensure_project_row(writer_, project, now);
  {
    auto s = writer_.cached(
        "INSERT INTO served_orders (project_id, client_id, test_order, model_version, created_at, changed_files)"
        " VALUES (?1, ?2, ?3, ?4, ?5, ?6)"
        " ON CONFLICT (project_id, client_id) DO UPDATE SET test_order = excluded.test_order,"
        "   model_version = excluded.model_version, created_at = excluded.created_at,"
        "   changed_files = excluded.changed_files");
    s->bind_int(1, project_id)
        .bind_text(2, cycle_id)
        .bind_text(3, order_json)
        .bind_int(4, static_cast<std::int64_t>(model_version))
        .bind_int(5, now);
    if (files_json) {
      s->bind_text(6, *files_json);
    } else {
      s->bind_null(6);
    }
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
