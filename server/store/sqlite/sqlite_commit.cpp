// SqliteStore::commit_cycle: one cycle in one write transaction on the writer connection, under the
// writer mutex, as a sequence of named steps (the duplicate and version checks, the cycle row, the test
// ids, the results, the revision disagreements, the histories, the model, the evaluation).
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/store/cycle_commit.h"
#include "server/store/cycle_test_ids.h"
#include "server/store/history_positions.h"
#include "server/store/revision_disagreements.h"
#include "server/store/sqlite/cycle_row.h"
#include "server/store/sqlite/model_rows.h"
#include "server/store/sqlite/multi_row_insert.h"
#include "server/store/sqlite/sqlite_store.h"
#include "server/store/sqlite/transaction.h"
#include "server/store/unix_time.h"
#include "server/store/verdict_text.h"

namespace qprio::store {

namespace {

// What every row of one commit is written under: the project, the new cycle's number and row id, the time.
struct CycleKey {
  std::int64_t project_id = 0;
  std::int64_t seq = 0;
  std::int64_t cycle_row = 0;
  std::int64_t now = 0;
};

std::int64_t insert_cycle_row(Connection& writer, const NewCycle& cycle, const CycleColumns& columns,
                              const CycleKey& key) {
  auto s = writer.cached(
      "INSERT INTO cycles (project_id, client_id, seq, content_hash, tests, failures, model_version, created_at,"
      " revision, changed_files, changed_file_count, change_failures, executed_order, model_delta)"
      " VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14)");
  s->bind_int(1, key.project_id)
      .bind_text(2, cycle.client_id)
      .bind_int(3, key.seq)
      .bind_text(4, cycle.content_hash)
      .bind_int(5, cycle.tests)
      .bind_int(6, cycle.failures)
      .bind_int(7, static_cast<std::int64_t>(cycle.model.version))
      .bind_int(8, key.now)
      .bind_optional_text(9, cycle.revision)
      .bind_optional_text(10, columns.changed_files)
      .bind_int(11, static_cast<std::int64_t>(cycle.changed_files.size()))
      .bind_optional_text(12, columns.change_failures)
      .bind_optional_text(13, columns.executed_order);
  // NULL on a checkpoint cycle (NewCycle::model_delta).
  if (cycle.model_delta.empty()) {
    s->bind_null(14);
  } else {
    s->bind_blob(14, cycle.model_delta);
  }
  s->run();
  return writer.last_insert_rowid();
}

// The ids the cache did not know, looked up by name or created (first seen in this cycle). Plain SELECT /
// INSERT instead of an UPSERT ... RETURNING: SQLite buffers RETURNING rows in an ephemeral table per
// execution, which made that form about ten times slower per row. A history of a test without a result
// in this cycle creates the test without making it "seen" in this cycle (last_seen_seq 0).
void resolve_test_ids(Connection& writer, const NewCycle& cycle, const CycleKey& key, CycleTestIds& ids) {
  auto find_test = writer.cached("SELECT id FROM tests WHERE project_id = ?1 AND name = ?2");
  auto add_test =
      writer.cached("INSERT INTO tests (project_id, name, first_seen_seq, last_seen_seq) VALUES (?1, ?2, ?3, ?4)");
  const auto id_of = [&](std::string_view name, std::int64_t seen_seq) {
    find_test->bind_int(1, key.project_id).bind_text(2, name);
    const bool exists = find_test->step();
    std::int64_t id = exists ? find_test->column_int(0) : 0;
    find_test->reset();
    if (!exists) {
      add_test->bind_int(1, key.project_id).bind_text(2, name).bind_int(3, key.seq).bind_int(4, seen_seq);
      add_test->run();
      add_test->reset();
      id = writer.last_insert_rowid();
    }
    return id;
  };
  if (ids.cached_results() < cycle.results.size()) {
    for (std::size_t k = 0; k < cycle.results.size(); ++k) {
      if (ids.results()[k] == 0) ids.resolve_result(k, id_of(cycle.results[k].test, key.seq));
    }
  }
  ids.assign_histories();
  for (std::size_t k = 0; k < cycle.histories.size(); ++k) {
    if (ids.histories()[k] == 0) ids.resolve_history(k, id_of(cycle.histories[k].test, 0));
  }
}

// A result's last-seen cycle is written with its history row (seen_seq, schema 7); only a result without
// a history in this cycle marks its tests row, one UPDATE per kRowsPerInsert tests.
void mark_results_seen(Connection& writer, const NewCycle& cycle, const CycleKey& key, const CycleTestIds& ids) {
  const std::vector<std::size_t> unmarked = results_without_history(cycle, ids.history_results());
  if (unmarked.empty()) return;
  constexpr std::string_view kMarkSeen = "UPDATE tests SET last_seen_seq = ?1 WHERE id IN (";
  static const std::string batch_sql = rows_sql(kMarkSeen, "@1", 1, 1, kRowsPerInsert).append(")");
  static const std::string single_sql = rows_sql(kMarkSeen, "@1", 1, 1, 1).append(")");
  auto batch = writer.cached(batch_sql);
  auto single = writer.cached(single_sql);
  const auto shared = [&](Statement& s) { s.bind_int(1, key.seq); };
  const auto bind = [&](Statement& s, int at, std::size_t k) { s.bind_int(at, ids.results()[unmarked[k]]); };
  insert_rows(*batch, *single, unmarked.size(), 1, 1, shared, bind);
}

void insert_results(Connection& writer, const NewCycle& cycle, const CycleKey& key, const CycleTestIds& ids) {
  constexpr std::string_view kInsert =
      "INSERT INTO results (cycle_id, test_id, verdict, duration, flaky, runs, runs_before) VALUES ";
  // Per row: ?1 (the cycle row) shared, then test_id, verdict, duration, flaky, runs, runs_before.
  constexpr std::string_view kRow = "(?1, @1, @2, @3, @4, @5, @6)";
  constexpr int kShared = 1, kColumns = 6;
  static const std::string batch_sql = rows_sql(kInsert, kRow, kShared, kColumns, kRowsPerInsert);
  static const std::string single_sql = rows_sql(kInsert, kRow, kShared, kColumns, 1);
  auto batch = writer.cached(batch_sql);
  auto single = writer.cached(single_sql);
  const auto shared = [&](Statement& s) { s.bind_int(1, key.cycle_row); };
  const auto bind = [&](Statement& s, int at, std::size_t k) {
    const auto& r = cycle.results[k];
    s.bind_int(at, ids.results()[k])
        .bind_text(at + 1, verdict_column(r.verdict))
        .bind_double(at + 2, r.duration)
        .bind_int(at + 3, r.flaky ? 1 : 0)
        .bind_int(at + 4, r.runs)
        .bind_optional_int(at + 5, r.runs_before ? std::optional<std::int64_t>(static_cast<std::int64_t>(*r.runs_before))
                                                 : std::nullopt);
  };
  insert_rows(*batch, *single, cycle.results.size(), kShared, kColumns, shared, bind);
}

// The earlier cycles of the revision, each one's results read in order of its primary key (one range of
// it) and decided on by the rule in memory: a walk of the rows instead of a seek per row.
void record_revision_disagreements(Connection& writer, const NewCycle& cycle, const CycleKey& key,
                                   const CycleTestIds& ids) {
  std::vector<std::pair<std::int64_t, std::uint64_t>> earlier;  // cycle row id, seq; newest first
  {
    static const std::string sql = earlier_cycles_of_revision_sql(SqlDialect::sqlite);
    auto s = writer.cached(sql);
    s->bind_int(1, key.project_id).bind_int(2, key.seq).bind_text(3, *cycle.revision).bind_int(4, kRevisionCyclesCompared);
    while (s->step()) earlier.emplace_back(s->column_int(0), static_cast<std::uint64_t>(s->column_int(1)));
  }
  if (earlier.empty()) return;
  RevisionDisagreements rule(cycle, ids.results());
  {
    auto read = writer.cached("SELECT test_id, verdict FROM results WHERE cycle_id = ?1");
    for (const auto& [cycle_id, seq] : earlier) {
      read->bind_int(1, cycle_id);
      while (read->step()) rule.ran_before(read->column_int(0), verdict_from_column(read->column_text(1)), seq, cycle_id);
      read->reset();
    }
  }
  const std::vector<RevisionDisagreement> found = rule.found();
  constexpr std::string_view kInsert = "INSERT INTO revision_disagreements (cycle_id, test_id, other_cycle_id) VALUES ";
  static const std::string batch_sql = rows_sql(kInsert, "(?1, @1, @2)", 1, 2, kRowsPerInsert);
  static const std::string single_sql = rows_sql(kInsert, "(?1, @1, @2)", 1, 2, 1);
  auto batch = writer.cached(batch_sql);
  auto single = writer.cached(single_sql);
  const auto shared = [&](Statement& s) { s.bind_int(1, key.cycle_row); };
  const auto bind = [&](Statement& s, int at, std::size_t k) {
    s.bind_int(at, found[k].test_id).bind_int(at + 1, found[k].other_cycle_id);
  };
  insert_rows(*batch, *single, found.size(), 1, 2, shared, bind);
}

void upsert_histories(Connection& writer, const NewCycle& cycle, const CycleKey& key, const CycleTestIds& ids) {
  constexpr std::string_view kInsert =
      "INSERT INTO test_histories (test_id, history, runs, last_verdict, last_seen_seq, expected_duration,"
      " updated_at, seen_seq, model_id) VALUES ";
  // Per row: test_id, history, runs, last_verdict, ?1 (the cycle's seq), expected_duration, ?2 (now),
  // seen_seq, model_id.
  constexpr std::string_view kRow = "(@1, @2, @3, @4, ?1, @5, ?2, @6, @7)";
  constexpr std::string_view kUpsert =
      " ON CONFLICT (test_id) DO UPDATE SET history = excluded.history, runs = excluded.runs,"
      "   last_verdict = excluded.last_verdict, last_seen_seq = excluded.last_seen_seq,"
      "   expected_duration = excluded.expected_duration, updated_at = excluded.updated_at,"
      "   seen_seq = max(test_histories.seen_seq, excluded.seen_seq), model_id = excluded.model_id";
  constexpr int kShared = 2, kColumns = 7;
  static const std::string batch_sql = rows_sql(kInsert, kRow, kShared, kColumns, kRowsPerInsert).append(kUpsert);
  static const std::string single_sql = rows_sql(kInsert, kRow, kShared, kColumns, 1).append(kUpsert);
  auto batch = writer.cached(batch_sql);
  auto single = writer.cached(single_sql);
  const auto shared = [&](Statement& s) { s.bind_int(1, key.seq).bind_int(2, key.now); };
  const auto bind = [&](Statement& s, int at, std::size_t k) {
    const auto& h = cycle.histories[k];
    s.bind_int(at, ids.histories()[k])
        .bind_blob(at + 1, h.history)
        .bind_int(at + 2, static_cast<std::int64_t>(h.runs))
        .bind_optional_text(at + 3, h.last_verdict ? std::optional<std::string_view>(verdict_column(*h.last_verdict))
                                                   : std::nullopt)
        .bind_double(at + 4, h.expected_duration)
        .bind_int(at + 5, ids.history_results()[k] != kNoResult ? key.seq : 0)
        .bind_int(at + 6, static_cast<std::int64_t>(h.model_id));
  };
  insert_rows(*batch, *single, cycle.histories.size(), kShared, kColumns, shared, bind);
}

// The model row; the model's checkpoint as of this cycle unless the cycle carries a delta (then the
// stored checkpoint stays and the cycle row keeps the delta, NewCycle::model_delta); and a checkpoint of
// the change evidence as of this cycle when the cycle carries one (without one the stored checkpoint
// stays and the cycle's change_failures carry what it taught, ModelRecord::change_evidence).
void write_model(Connection& writer, const NewCycle& cycle, const CycleKey& key) {
  const ModelRecord& model = cycle.model;
  upsert_model_row(writer, key.project_id, model, key.now);
  if (cycle.model_delta.empty()) write_model_checkpoint(writer, key.project_id, model, key.seq, key.now);
  if (!model.change_evidence.empty()) upsert_change_evidence(writer, key.project_id, model.change_evidence, key.seq, key.now);
}

void insert_evaluation(Connection& writer, const Evaluation& evaluation, const CycleKey& key) {
  auto s = writer.cached(
      "INSERT INTO evaluations (cycle_id, apfd, apfdc, nrpa, source, first_failure_seconds, baseline, baseline_apfd,"
      " baseline_apfdc, baseline_nrpa, baseline_first_failure_seconds, change_moved_order)"
      " VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12)");
  const auto& baseline = evaluation.baseline;
  const OrderScores none;
  const OrderScores& b = baseline ? baseline->scores : none;
  const auto& moved = evaluation.change_moved_order;
  s->bind_int(1, key.cycle_row)
      .bind_optional_double(2, evaluation.apfd)
      .bind_optional_double(3, evaluation.apfdc)
      .bind_optional_double(4, evaluation.nrpa)
      .bind_text(5, to_string(evaluation.source))
      .bind_optional_double(6, evaluation.first_failure_seconds)
      .bind_optional_text(7, baseline ? std::optional<std::string_view>(baseline->name) : std::nullopt)
      .bind_optional_double(8, b.apfd)
      .bind_optional_double(9, b.apfdc)
      .bind_optional_double(10, b.nrpa)
      .bind_optional_double(11, b.first_failure_seconds)
      .bind_optional_int(12, moved ? std::optional<std::int64_t>(*moved ? 1 : 0) : std::nullopt);
  s->run();
}

void insert_detection(Connection& writer, const DetectionPoints& d, const CycleKey& key) {
  auto s = writer.cached(
      "INSERT INTO cycle_detections (cycle_id, cycle_seconds, qprio, baseline, optimal, ran_everything)"
      " VALUES (?1, ?2, ?3, ?4, ?5, ?6)");
  // bind_text keeps a view: the texts must live until run().
  const std::string qprio = nlohmann::json(d.qprio).dump(), baseline = nlohmann::json(d.baseline).dump(),
                    optimal = nlohmann::json(d.optimal).dump();
  s->bind_int(1, key.cycle_row)
      .bind_double(2, d.cycle_seconds)
      .bind_text(3, qprio)
      .bind_text(4, baseline)
      .bind_text(5, optimal)
      .bind_int(6, d.ran_everything ? 1 : 0);
  s->run();
}

}  // namespace

CommitOutcome SqliteStore::commit_cycle(const NewCycle& cycle) {
  const CycleColumns columns = prepare_cycle_columns(cycle);  // before the transaction: refused early
  CycleKey key;
  key.now = unix_time_ms();
  std::lock_guard lock(writer_mutex_);
  Transaction transaction(writer_);
  check_test_id_cache();
  const CachedProject project = ensure_project(writer_, cycle.project, key.now);
  key.project_id = project.id;
  if (auto existing = find_cycle_row(writer_, key.project_id, cycle.project, cycle.client_id)) {
    return CommitOutcome{false, std::move(*existing)};
  }
  if (cycle.base_model_version) check_model_version(cycle, stored_model_version(writer_, key.project_id));
  key.seq = static_cast<std::int64_t>(newest_seq(writer_, key.project_id)) + 1;
  key.cycle_row = insert_cycle_row(writer_, cycle, columns, key);
  CycleTestIds ids(test_ids_, project, cycle);
  resolve_test_ids(writer_, cycle, key, ids);
  mark_results_seen(writer_, cycle, key, ids);
  insert_results(writer_, cycle, key, ids);
  if (cycle.revision) record_revision_disagreements(writer_, cycle, key, ids);
  upsert_histories(writer_, cycle, key, ids);
  write_model(writer_, cycle, key);
  insert_evaluation(writer_, cycle.evaluation, key);
  if (cycle.evaluation.detection) insert_detection(writer_, *cycle.evaluation.detection, key);
  transaction.commit();
  ids.remember_committed();  // committed: the ids looked up or created here may be trusted by the next commits
  return committed_outcome(cycle, static_cast<std::uint64_t>(key.seq), key.now);
}

}  // namespace qprio::store
