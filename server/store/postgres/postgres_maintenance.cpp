// PostgresStore's maintenance: the project names the retention pruner walks, one retention step (the
// raw results of old cycles deleted in a short transaction), and a model repair's two halves (the
// retained cycles read in one snapshot, the rebuilt model and histories written under the project's row
// lock). Thread-safe as PostgresStore: each call borrows its own pooled connection.
#include <string>

#include <nlohmann/json.hpp>

#include "server/store/file_list.h"
#include "server/store/postgres/pg_rows.h"
#include "server/store/postgres/pg_snapshot.h"
#include "server/store/postgres/postgres_store.h"
#include "server/store/shared_statements.h"
#include "server/store/unix_time.h"
#include "server/store/verdict_text.h"

namespace qprio::store {

using pg::PgParams;
using pg::PgResult;
using pg::PgTransaction;
using pg::PgTransactionMode;

namespace {

// Row `i` of the cycles listed by for_each_retained_cycle, without its results.
CycleResults retained_cycle(const PgResult& cycles, int i, std::string_view project) {
  CycleResults current;
  current.cycle.project = std::string(project);
  current.cycle.client_id = std::string(cycles.text(i, 1));
  current.cycle.seq = static_cast<std::uint64_t>(cycles.integer(i, 2));
  current.cycle.content_hash = std::string(cycles.text(i, 3));
  current.cycle.tests = static_cast<std::uint32_t>(cycles.integer(i, 4));
  current.cycle.failures = static_cast<std::uint32_t>(cycles.integer(i, 5));
  current.cycle.model_version = static_cast<std::uint64_t>(cycles.integer(i, 6));
  current.cycle.created_at_ms = cycles.integer(i, 7);
  if (!cycles.is_null(i, 8)) {
    current.changed_files =
        file_list_from_column(cycles.text(i, 8), "changed files of cycle '" + current.cycle.client_id + "'");
  }
  return current;
}

// The rebuilt histories as one JSON batch (json_to_recordset on the server), blobs in hex.
std::string history_batch(const std::vector<TestHistoryRecord>& histories) {
  nlohmann::json batch = nlohmann::json::array();
  for (const auto& h : histories) {
    nlohmann::json row = {{"t", h.test}, {"h", pg::hex_of(h.history)}, {"r", h.runs}, {"e", h.expected_duration}};
    row["v"] = h.last_verdict ? nlohmann::json(verdict_column(*h.last_verdict)) : nlohmann::json(nullptr);
    row["m"] = h.model_id;
    row["s"] = h.last_seen_seq;
    batch.push_back(std::move(row));
  }
  try {
    return batch.dump();
  } catch (const nlohmann::json::exception& e) {
    // e.g. a name that is not UTF-8
    throw StoreError(StoreErrorKind::invalid_argument, std::string("rebuilt histories cannot be stored: ") + e.what());
  }
}

// Each history row's seen_seq (schema 2) goes back to its tests row first: the rows are replaced next,
// and the tests row then keeps the last-seen cycle.
void replace_histories(pg::PgConnection& c, std::int64_t project_id, std::string_view project,
                       const std::string& histories_json, std::size_t histories, std::int64_t now) {
  c.exec("UPDATE tests t SET last_seen_seq = f.seen_seq FROM test_histories f"
         " WHERE f.test_id = t.id AND t.project_id = $1 AND f.seen_seq > t.last_seen_seq",
         PgParams().integer(project_id), "keeping the tests' last-seen cycles");
  c.exec("DELETE FROM test_histories WHERE test_id IN (SELECT id FROM tests WHERE project_id = $1)",
         PgParams().integer(project_id), "removing the old histories");
  const PgResult written = c.exec(
      "WITH x AS (SELECT * FROM json_to_recordset($2::json)"
      "             AS x(t text, h text, r bigint, v text, e float8, s bigint, m bigint))"
      " INSERT INTO test_histories (test_id, history, runs, last_verdict, last_seen_seq, expected_duration, updated_at,"
      "                             model_id)"
      " SELECT t.id, decode(x.h, 'hex'), x.r, x.v, x.s, x.e, $3, x.m FROM x JOIN tests t ON t.project_id = $1 AND t.name = x.t",
      PgParams().integer(project_id).text(histories_json).integer(now), "writing the rebuilt histories");
  if (written.affected() != static_cast<std::int64_t>(histories)) {
    throw StoreError(StoreErrorKind::invalid_argument,
                     "a rebuilt history names a test which project '" + std::string(project) + "' does not have");
  }
}

// A repair's model row, its checkpoint and its evidence, replaced as given (the evidence also by none:
// the stored blob may be the undecodable one being repaired), as of the newest cycle: no older cycle's
// delta or log is replayed onto it, and the deltas the checkpoint supersedes are cleared.
void replace_model(pg::PgConnection& c, std::int64_t project_id, const ModelRecord& model, std::int64_t now) {
  static const std::string model_sql = upsert_model_sql(SqlDialect::postgres);
  static const std::string clear_sql = clear_superseded_deltas_sql(SqlDialect::postgres);
  static const std::string checkpoint_sql = upsert_model_checkpoint_sql(SqlDialect::postgres);
  static const std::string evidence_sql = upsert_change_evidence_sql(SqlDialect::postgres);
  c.exec(model_sql, pg::model_params(project_id, model, now), "writing the model");
  const auto newest = static_cast<std::int64_t>(pg::newest_seq(c, project_id));
  // In this order: the clearing finds the superseded cycles by the old checkpoint's seq.
  c.exec(clear_sql, PgParams().integer(project_id), "clearing the superseded model deltas");
  c.exec(checkpoint_sql, pg::model_checkpoint_params(project_id, model, newest, now), "writing the model checkpoint");
  c.exec(evidence_sql, PgParams().integer(project_id).bytes(model.change_evidence).integer(newest).integer(now),
         "writing the change evidence");
}

}  // namespace

std::vector<std::string> PostgresStore::project_names() const {
  auto c = queries_.acquire();
  const PgResult r = c->exec("SELECT name FROM projects ORDER BY name", {}, "listing projects");
  std::vector<std::string> names;
  names.reserve(static_cast<std::size_t>(r.rows()));
  for (int i = 0; i < r.rows(); ++i) names.emplace_back(r.text(i, 0));
  return names;
}

PruneStep PostgresStore::prune_results(std::string_view project, std::uint64_t retain_cycles, std::uint64_t after_seq,
                                       std::size_t max_rows, std::size_t max_cycles) {
  if (retain_cycles == 0) throw StoreError(StoreErrorKind::invalid_argument, "retain_cycles must be at least 1");
  PruneStep step;
  step.through_seq = after_seq;
  auto lease = queries_.acquire();
  pg::PgConnection& c = *lease;
  PgTransaction transaction(c, PgTransactionMode::write);
  const auto project_id = pg::find_project_id(c, project);
  if (!project_id) return step;
  step.project_id = *project_id;
  const std::uint64_t newest = pg::newest_seq(c, *project_id);
  if (newest <= retain_cycles) return step;
  const std::uint64_t last_to_prune = newest - retain_cycles;
  if (last_to_prune <= after_seq) {
    step.through_seq = last_to_prune;
    return step;
  }
  const PgResult cycles = c.exec(
      "SELECT id, seq FROM cycles WHERE project_id = $1 AND seq > $2 AND seq <= $3 ORDER BY seq LIMIT $4",
      PgParams()
          .integer(*project_id)
          .integer(static_cast<std::int64_t>(after_seq))
          .integer(static_cast<std::int64_t>(last_to_prune))
          .integer(static_cast<std::int64_t>(max_cycles)),
      "listing cycles to prune");
  for (int i = 0; i < cycles.rows(); ++i) {
    const auto deleted = static_cast<std::uint64_t>(
        c.exec("DELETE FROM results WHERE cycle_id = $1", PgParams().integer(cycles.integer(i, 0)), "pruning results")
            .affected());
    step.rows += deleted;
    if (deleted > 0) ++step.cycles;
    step.through_seq = static_cast<std::uint64_t>(cycles.integer(i, 1));
    if (step.rows >= max_rows) break;
  }
  transaction.commit();
  step.done = step.through_seq >= last_to_prune;
  return step;
}

std::optional<RetainedHistory> PostgresStore::for_each_retained_cycle(
    std::string_view project, const std::function<void(const CycleResults&)>& each) const {
  return pg::read_project(queries_, project, [&](pg::PgConnection& c, std::int64_t project_id) {
    RetainedHistory history;
    {
      const PgResult r = c.exec("SELECT version FROM models WHERE project_id = $1", PgParams().integer(project_id),
                                "reading the model version");
      if (r.rows() > 0) history.model_version = static_cast<std::uint64_t>(r.integer(0, 0));
    }
    // The cycles first, then each one's results: one cycle's rows in memory at a time.
    const PgResult cycles = c.exec(
        "SELECT id, client_id, seq, content_hash, tests, failures, model_version, created_at, changed_files"
        "  FROM cycles WHERE project_id = $1 ORDER BY seq",
        PgParams().integer(project_id), "listing the cycles");
    for (int i = 0; i < cycles.rows(); ++i) {
      const PgResult r = c.exec(
          "SELECT t.name, r.verdict, r.duration, r.flaky, r.runs FROM results r JOIN tests t ON t.id = r.test_id"
          " WHERE r.cycle_id = $1 ORDER BY t.name COLLATE \"C\"",
          PgParams().integer(cycles.integer(i, 0)), "reading a cycle's results");
      if (r.rows() == 0) {
        ++history.cycles_without_results;
        continue;
      }
      CycleResults current = retained_cycle(cycles, i, project);
      current.results.reserve(static_cast<std::size_t>(r.rows()));
      for (int k = 0; k < r.rows(); ++k) current.results.push_back(pg::read_result(r, k, 0));
      each(current);
    }
    return std::optional<RetainedHistory>(history);
  });
}

bool PostgresStore::replace_model_and_histories(std::string_view project, std::uint64_t expected_version,
                                                const ModelRecord& model,
                                                const std::vector<TestHistoryRecord>& histories) {
  const std::string histories_json = history_batch(histories);
  const std::int64_t now = unix_time_ms();
  auto lease = queries_.acquire();
  pg::PgConnection& c = *lease;
  PgTransaction transaction(c, PgTransactionMode::write);
  const auto project_id = pg::find_project_id(c, project);
  if (!project_id) return false;
  // The commits' row lock (postgres_commit.cpp): no commit of the project runs beside the repair.
  c.exec("SELECT id FROM projects WHERE id = $1 FOR NO KEY UPDATE", PgParams().integer(*project_id),
         "locking the project");
  const PgResult stored = c.exec("SELECT version FROM models WHERE project_id = $1", PgParams().integer(*project_id),
                                 "reading the model version");
  if ((stored.rows() == 0 ? 0 : static_cast<std::uint64_t>(stored.integer(0, 0))) != expected_version) return false;
  replace_histories(c, *project_id, project, histories_json, histories.size(), now);
  replace_model(c, *project_id, model, now);
  transaction.commit();
  return true;
}

}  // namespace qprio::store
