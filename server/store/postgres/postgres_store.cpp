// PostgresStore's construction, writes, project locks and maintenance. A commit is a handful of
// statements whatever the cycle's size: its results and histories travel as one typed array per
// column (unnest), not one round trip per row.
#include "server/store/postgres/postgres_store.h"

#include <chrono>
#include <string>

#include <nlohmann/json.hpp>

#include "server/store/cycle_validation.h"
#include "server/store/file_list.h"
#include "server/store/history_positions.h"
#include "server/store/postgres/pg_migrate.h"
#include "server/store/postgres/pg_rows.h"
#include "server/store/verdict_text.h"

namespace qprio::store {

using pg::PgParams;
using pg::PgResult;
using pg::PgTransaction;
using pg::PgTransactionMode;

namespace {

// The class of the two-key advisory locks of projects ('qpri', as SQLite's application_id); the
// second key is hashtext(project). Two projects that share a hash only take turns.
constexpr std::int64_t kProjectLockClass = 0x71707269;

std::int64_t now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

[[noreturn]] void invalid(const std::string& message) { throw StoreError(StoreErrorKind::invalid_argument, message); }

std::string dump_batch(const nlohmann::json& batch, std::string_view what) {
  try {
    return batch.dump();
  } catch (const nlohmann::json::exception& e) {
    invalid(std::string(what) + " cannot be stored: " + e.what());  // e.g. a name that is not UTF-8
  }
}

std::int64_t ensure_project_row(pg::PgConnection& c, std::string_view project, std::int64_t now) {
  c.exec("INSERT INTO projects (name, created_at) VALUES ($1, $2) ON CONFLICT (name) DO NOTHING",
         PgParams().text(project).integer(now), "creating the project");
  return *pg::find_project_id(c, project);
}

// Locks the project's row until the transaction ends: every commit of the project, from any replica,
// passes here one at a time, and (READ COMMITTED) each later statement sees what the previous
// holder committed. NO KEY UPDATE, so other transactions' foreign-key checks on the row do not wait.
void lock_project_row(pg::PgConnection& c, std::int64_t project_id) {
  c.exec("SELECT id FROM projects WHERE id = $1 FOR NO KEY UPDATE", PgParams().integer(project_id),
         "locking the project");
}

std::uint64_t stored_model_version(pg::PgConnection& c, std::int64_t project_id) {
  const PgResult r = c.exec("SELECT version FROM models WHERE project_id = $1", PgParams().integer(project_id),
                            "reading the model version");
  return r.rows() == 0 ? 0 : static_cast<std::uint64_t>(r.integer(0, 0));
}

constexpr std::string_view kUpsertModel =
    "INSERT INTO models (project_id, version, model_blob, hyperparameters, cycles_seen, updated_at)"
    " VALUES ($1, $2, $3, $4, $5, $6)"
    " ON CONFLICT (project_id) DO UPDATE SET version = excluded.version, model_blob = excluded.model_blob,"
    "   hyperparameters = excluded.hyperparameters, cycles_seen = excluded.cycles_seen,"
    "   updated_at = excluded.updated_at";
// A checkpoint of the change evidence as of cycle $3 (see SQLite's store_write.cpp).
constexpr std::string_view kUpsertEvidence =
    "INSERT INTO change_evidence (project_id, evidence, seq, updated_at) VALUES ($1, $2, $3, $4)"
    " ON CONFLICT (project_id) DO UPDATE SET evidence = excluded.evidence, seq = excluded.seq,"
    "   updated_at = excluded.updated_at";

PgParams model_params(std::int64_t project_id, const ModelRecord& model, std::int64_t now) {
  PgParams params;
  params.integer(project_id)
      .integer(static_cast<std::int64_t>(model.version))
      .bytes(model.model_blob)
      .text(model.hyperparameters)
      .integer(static_cast<std::int64_t>(model.cycles_seen))
      .integer(now);
  return params;
}

// A repair's model row and its evidence, replaced as given (also by none: the stored blob may be the
// undecodable one being repaired), as of the newest cycle: no older cycle's log is replayed onto it.
void replace_model(pg::PgConnection& c, std::int64_t project_id, const ModelRecord& model, std::int64_t now) {
  c.exec(kUpsertModel, model_params(project_id, model, now), "writing the model");
  const std::int64_t newest = c.exec("SELECT COALESCE(MAX(seq), 0) FROM cycles WHERE project_id = $1",
                                     PgParams().integer(project_id), "reading the newest cycle")
                                  .integer(0, 0);
  c.exec(kUpsertEvidence, PgParams().integer(project_id).bytes(model.change_evidence).integer(newest).integer(now),
         "writing the change evidence");
}

nlohmann::json history_batch(const std::vector<TestHistoryRecord>& histories, bool with_seen_seq) {
  nlohmann::json batch = nlohmann::json::array();
  for (const auto& h : histories) {
    nlohmann::json row = {{"t", h.test},
                          {"h", pg::hex_of(h.history)},
                          {"r", h.runs},
                          {"e", h.expected_duration}};
    row["v"] = h.last_verdict ? nlohmann::json(verdict_column(*h.last_verdict)) : nlohmann::json(nullptr);
    row["m"] = h.model_id;
    if (with_seen_seq) row["s"] = h.last_seen_seq;
    batch.push_back(std::move(row));
  }
  return batch;
}

// The earlier cycles of the same revision consulted per commit, as in SQLite (store_write.cpp).
constexpr int kRevisionCyclesCompared = 20;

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
  schema_version_ = pg::migrate_postgres(*lease);
}

std::int64_t PostgresStore::ensure_project(std::string_view project) {
  if (project.empty()) invalid("project name is empty");
  auto c = queries_.acquire();
  PgTransaction transaction(*c, PgTransactionMode::write);
  const auto id = ensure_project_row(*c, project, now_ms());
  transaction.commit();
  return id;
}

CommitOutcome PostgresStore::commit_cycle(const NewCycle& cycle) {
  validate_new_cycle(cycle);
  const std::optional<std::string> changed_files =
      file_list_column(cycle.changed_files, "changed files of cycle '" + cycle.cycle_id + "'");
  const std::optional<std::string> change_failures = id_list_column(cycle.change_failures, changed_files.has_value());
  const std::optional<std::string> executed_order =
      file_list_column(cycle.executed_order, "executed order of cycle '" + cycle.cycle_id + "'");
  const std::int64_t now = now_ms();

  // Which result each history belongs to, and every history's blob in one buffer: one binary bytea whose
  // slices the statement cuts, instead of an array of hex texts twice the size for the server to parse.
  // Built before the transaction starts: no row lock is held meanwhile.
  const std::vector<std::size_t> history_result = history_result_positions(cycle);
  // (A buffer beyond 1 GB, or offsets beyond integer, are refused by the server: invalid_argument.)
  Blob all_blobs;
  {
    std::size_t total = 0;
    for (const auto& h : cycle.histories) total += h.history.size();
    all_blobs.reserve(total);
    for (const auto& h : cycle.histories) all_blobs.insert(all_blobs.end(), h.history.begin(), h.history.end());
  }
  std::vector<std::string_view> result_names;
  result_names.reserve(cycle.results.size());
  for (const auto& r : cycle.results) result_names.push_back(r.test);

  auto lease = queries_.acquire();
  pg::PgConnection& c = *lease;
  PgTransaction transaction(c, PgTransactionMode::write);

  // Round trip 1: the project (created on first use) and its row lock, then, seeing what the previous
  // holder of the lock committed, the duplicate check, the model version and the next sequence number.
  std::vector<pg::PgStatement> head;
  head.push_back({"INSERT INTO projects (name, created_at) VALUES ($1, $2) ON CONFLICT (name) DO NOTHING",
                  PgParams().text(cycle.project).integer(now), "creating the project"});
  head.push_back({"SELECT id, created_at FROM projects WHERE name = $1 FOR NO KEY UPDATE", PgParams().text(cycle.project),
                  "locking the project"});
  head.push_back({pg::kFindCycleByProjectName, PgParams().text(cycle.project).text(cycle.cycle_id), "finding the cycle"});
  head.push_back({"SELECT COALESCE((SELECT m.version FROM models m WHERE m.project_id = p.id), 0),"
                  "       (SELECT COALESCE(MAX(c.seq), 0) + 1 FROM cycles c WHERE c.project_id = p.id)"
                  "  FROM projects p WHERE p.name = $1",
                  PgParams().text(cycle.project), "numbering the cycle"});
  const std::vector<PgResult> found = c.exec_pipeline(head);
  const std::int64_t project_id = found[1].integer(0, 0);
  const CachedProject cache_key{project_id, found[1].integer(0, 1)};
  if (auto existing = pg::read_cycle_row(found[2], cycle.project, cycle.cycle_id)) {
    return CommitOutcome{false, std::move(*existing)};
  }
  const auto stored = static_cast<std::uint64_t>(found[3].integer(0, 0));
  const std::int64_t seq = found[3].integer(0, 1);
  if (cycle.base_model_version && stored != *cycle.base_model_version) {
    throw StoreError(StoreErrorKind::conflict, "project '" + cycle.project + "': the model was trained from version " +
                                                   std::to_string(*cycle.base_model_version) + " but version " +
                                                   std::to_string(stored) + " is committed");
  }

  // Round trip 2: every row of the cycle and the COMMIT. Later statements find the new cycle row by
  // (project_id, seq), so none needs an earlier one's answer on this side.
  constexpr std::string_view kThisCycle = "(SELECT id FROM cycles WHERE project_id = $1 AND seq = $2)";
  std::vector<pg::PgStatement> rows;
  rows.push_back({"INSERT INTO cycles (project_id, client_id, seq, content_hash, tests, failures, model_version,"
                  " created_at, revision, changed_files, changed_file_count, change_failures, executed_order)"
                  " VALUES ($1, $3, $2, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13)",
                  PgParams()
                      .integer(project_id)
                      .integer(seq)
                      .text(cycle.cycle_id)
                      .text(cycle.content_hash)
                      .integer(cycle.tests)
                      .integer(cycle.failures)
                      .integer(static_cast<std::int64_t>(cycle.model.version))
                      .integer(now)
                      .optional_text(cycle.revision)
                      .optional_text(changed_files)
                      .integer(static_cast<std::int64_t>(cycle.changed_files.size()))
                      .optional_text(change_failures)
                      .optional_text(executed_order),
                  "writing the cycle"});
  // The cycle's results: those of tests whose ids are cached by id, the others by name in a statement
  // that creates the new tests and answers every id it resolved (cached once this commits). A commit
  // rewrites no tests row of a test with a history in the cycle: its last-seen cycle is the history
  // row's seen_seq (schema 2).
  std::vector<std::int64_t> result_ids(cycle.results.size());
  const std::size_t cached = test_ids_.find(cache_key, result_names, result_ids);
  const auto results_of = [&](bool known) {
    pg::ArrayLiteral keys, verdicts, durations, flaky, runs, runs_before;
    for (std::size_t k = 0; k < cycle.results.size(); ++k) {
      if ((result_ids[k] != 0) != known) continue;
      const auto& r = cycle.results[k];
      if (known) {
        keys.integer(result_ids[k]);
      } else {
        keys.text(r.test);
      }
      verdicts.text(verdict_column(r.verdict));
      durations.real(r.duration);
      flaky.integer(r.flaky ? 1 : 0);
      runs.integer(r.runs);
      if (r.runs_before) {
        runs_before.integer(static_cast<std::int64_t>(*r.runs_before));
      } else {
        runs_before.null();
      }
    }
    PgParams params;
    params.integer(project_id)
        .integer(seq)
        .text(keys.str())
        .text(verdicts.str())
        .text(durations.str())
        .text(flaky.str())
        .text(runs.str())
        .text(runs_before.str());
    return params;
  };
  const std::string kResultsFromX = std::string(" INSERT INTO results (cycle_id, test_id, verdict, duration, flaky, runs, runs_before)"
                                                " SELECT ") + std::string(kThisCycle);
  std::size_t known_statement = 0, unknown_statement = 0;
  if (cached > 0) {
    known_statement = rows.size();
    rows.push_back({"WITH x AS (SELECT * FROM unnest($3::bigint[], $4::text[], $5::float8[], $6::smallint[],"
                    "                                $7::integer[], $8::bigint[]) AS x(i, v, d, f, r, b))" +
                        kResultsFromX + ", x.i, x.v, x.d, x.f, x.r, x.b FROM x",
                    results_of(true), "writing the results"});
  }
  const std::size_t uncached = cycle.results.size() - cached;
  if (uncached > 0) {
    // Tests rows are only read (snapshot of the statement's start) or inserted (RETURNING), never
    // updated: each name gets exactly one id, from `added` or from `found`.
    unknown_statement = rows.size();
    rows.push_back({"WITH x AS (SELECT * FROM unnest($3::text[], $4::text[], $5::float8[], $6::smallint[],"
                    "                                $7::integer[], $8::bigint[]) AS x(t, v, d, f, r, b)),"
                    " added AS (INSERT INTO tests (project_id, name, first_seen_seq, last_seen_seq)"
                    "             SELECT $1, x.t, $2, $2 FROM x ON CONFLICT (project_id, name) DO NOTHING"
                    "           RETURNING id, name),"
                    " ids AS (SELECT id, name FROM added"
                    "         UNION ALL SELECT t.id, t.name FROM tests t JOIN x ON t.project_id = $1 AND t.name = x.t),"
                    " written AS (" + kResultsFromX.substr(1) + ", ids.id, x.v, x.d, x.f, x.r, x.b"
                    "               FROM x JOIN ids ON ids.name = x.t)"
                    " SELECT id, name FROM ids",
                    results_of(false), "writing the results"});
  }
  if (cycle.revision) {
    // For each test of this cycle that passed where an earlier cycle of the same revision failed it
    // (or the other way round), one row naming the newest such cycle.
    rows.push_back({"WITH me AS " + std::string(kThisCycle) +
                        " INSERT INTO revision_disagreements (cycle_id, test_id, other_cycle_id)"
                        " SELECT DISTINCT ON (now.test_id) now.cycle_id, now.test_id, o.id"
                        "   FROM (SELECT id, seq FROM cycles WHERE project_id = $1 AND revision = $3 AND seq <> $2"
                        "          ORDER BY seq DESC LIMIT $4) o"
                        "   JOIN results r ON r.cycle_id = o.id"
                        "   JOIN results now ON now.cycle_id = (SELECT id FROM me) AND now.test_id = r.test_id"
                        "  WHERE now.verdict <> 'skipped' AND r.verdict <> 'skipped'"
                        "    AND (now.verdict IN ('failed', 'error')) <> (r.verdict IN ('failed', 'error'))"
                        "  ORDER BY now.test_id, o.seq DESC"
                        " ON CONFLICT (cycle_id, test_id) DO NOTHING",
                    PgParams().integer(project_id).integer(seq).text(*cycle.revision).integer(kRevisionCyclesCompared),
                    "recording revision disagreements"});
  }
  {
    // A result without a history in this cycle (which the daemon never sends) marks its tests row.
    std::vector<char> with_history(cycle.results.size(), 0);
    for (const std::size_t r : history_result) {
      if (r != kNoResult) with_history[r] = 1;
    }
    pg::ArrayLiteral unmarked;
    bool any = false;
    for (std::size_t k = 0; k < cycle.results.size(); ++k) {
      if (with_history[k]) continue;
      unmarked.text(cycle.results[k].test);
      any = true;
    }
    if (any) {
      rows.push_back({"UPDATE tests SET last_seen_seq = $2 WHERE project_id = $1 AND name = ANY($3::text[])",
                      PgParams().integer(project_id).integer(seq).text(unmarked.str()), "marking tests seen"});
    }
  }
  // The histories: by cached id, else by name (after the statements above created the tests). A
  // history for a test without a result in this cycle creates the test without making it "seen" in
  // this cycle (last_seen_seq 0, seen_seq kept), as in SQLite.
  std::vector<std::int64_t> history_ids(cycle.histories.size());
  {
    std::vector<std::string_view> names;
    std::vector<std::size_t> at;
    for (std::size_t k = 0; k < cycle.histories.size(); ++k) {
      if (history_result[k] != kNoResult) {
        history_ids[k] = result_ids[history_result[k]];
      } else {
        names.push_back(cycle.histories[k].test);
        at.push_back(k);
      }
    }
    if (!names.empty()) {
      std::vector<std::int64_t> ids(names.size());
      test_ids_.find(cache_key, names, ids);
      pg::ArrayLiteral history_only;
      bool any = false;
      for (std::size_t i = 0; i < names.size(); ++i) {
        history_ids[at[i]] = ids[i];
        if (ids[i] == 0) {
          history_only.text(names[i]);
          any = true;
        }
      }
      if (any) {
        rows.push_back({"INSERT INTO tests (project_id, name, first_seen_seq, last_seen_seq)"
                        " SELECT $1, t, $2, 0 FROM unnest($3::text[]) t ON CONFLICT (project_id, name) DO NOTHING",
                        PgParams().integer(project_id).integer(seq).text(history_only.str()),
                        "creating tests of histories"});
      }
    }
  }
  constexpr std::string_view kUpsertHistories =
      " ON CONFLICT (test_id) DO UPDATE SET history = excluded.history, runs = excluded.runs,"
      "   last_verdict = excluded.last_verdict, last_seen_seq = excluded.last_seen_seq,"
      "   expected_duration = excluded.expected_duration, updated_at = excluded.updated_at,"
      "   seen_seq = GREATEST(test_histories.seen_seq, excluded.seen_seq), model_id = excluded.model_id";
  const auto histories_of = [&](bool known) {
    pg::ArrayLiteral keys, offsets, lengths, history_runs, last_verdicts, expected, seen, model_ids;
    std::size_t offset = 0;
    for (std::size_t k = 0; k < cycle.histories.size(); ++k) {
      const auto& h = cycle.histories[k];
      const std::size_t at = offset;
      offset += h.history.size();
      if ((history_ids[k] != 0) != known) continue;
      if (known) {
        keys.integer(history_ids[k]);
      } else {
        keys.text(h.test);
      }
      offsets.integer(static_cast<std::int64_t>(at) + 1);  // substring counts from 1
      lengths.integer(static_cast<std::int64_t>(h.history.size()));
      history_runs.integer(static_cast<std::int64_t>(h.runs));
      if (h.last_verdict) {
        last_verdicts.text(verdict_column(*h.last_verdict));
      } else {
        last_verdicts.null();
      }
      expected.real(h.expected_duration);
      seen.integer(history_result[k] != kNoResult ? 1 : 0);
      model_ids.integer(static_cast<std::int64_t>(h.model_id));
    }
    PgParams params;
    // By id the statement needs no project ($1 is the project only in the by-name form).
    if (!known) params.integer(project_id);
    params.integer(seq)
        .bytes(all_blobs)
        .integer(now)
        .text(keys.str())
        .text(offsets.str())
        .text(lengths.str())
        .text(history_runs.str())
        .text(last_verdicts.str())
        .text(expected.str())
        .text(seen.str())
        .text(model_ids.str());
    return params;
  };
  std::size_t known_histories = 0;
  for (const std::int64_t id : history_ids) known_histories += id != 0 ? 1 : 0;
  constexpr std::string_view kHistoryColumns =
      "INSERT INTO test_histories (test_id, history, runs, last_verdict, last_seen_seq, expected_duration,"
      "                            updated_at, seen_seq, model_id)";
  if (known_histories > 0) {
    rows.push_back({std::string(kHistoryColumns) +
                        " SELECT x.i, substring($2::bytea FROM x.o FOR x.n), x.r, x.v, $1, x.e, $3, x.s * $1, x.m"
                        "   FROM unnest($4::bigint[], $5::integer[], $6::integer[], $7::bigint[], $8::text[],"
                        "               $9::float8[], $10::bigint[], $11::bigint[]) AS x(i, o, n, r, v, e, s, m)" +
                        std::string(kUpsertHistories),
                    histories_of(true), "writing the histories"});
  }
  if (known_histories < cycle.histories.size()) {
    rows.push_back({std::string(kHistoryColumns) +
                        " SELECT t.id, substring($3::bytea FROM x.o FOR x.n), x.r, x.v, $2, x.e, $4, x.s * $2, x.m"
                        "   FROM unnest($5::text[], $6::integer[], $7::integer[], $8::bigint[], $9::text[],"
                        "               $10::float8[], $11::bigint[], $12::bigint[]) AS x(t, o, n, r, v, e, s, m)"
                        "   JOIN tests t ON t.project_id = $1 AND t.name = x.t" +
                        std::string(kUpsertHistories),
                    histories_of(false), "writing the histories"});
  }
  rows.push_back({std::string(kUpsertModel), model_params(project_id, cycle.model, now), "writing the model"});
  if (!cycle.model.change_evidence.empty()) {
    rows.push_back({std::string(kUpsertEvidence),
                    PgParams().integer(project_id).bytes(cycle.model.change_evidence).integer(seq).integer(now),
                    "writing the change evidence"});
  }
  {
    const auto& baseline = cycle.evaluation.baseline;
    const OrderScores none;
    const OrderScores& b = baseline ? baseline->scores : none;
    rows.push_back({"INSERT INTO evaluations (cycle_id, apfd, apfdc, nrpa, source, first_failure_seconds, baseline,"
                    " baseline_apfd, baseline_apfdc, baseline_nrpa, baseline_first_failure_seconds, change_moved_order)"
                    " SELECT id, $3::float8, $4::float8, $5::float8, $6, $7::float8, $8, $9::float8, $10::float8,"
                    "        $11::float8, $12::float8, $13::smallint"
                    "   FROM cycles WHERE project_id = $1 AND seq = $2",
                    PgParams()
                        .integer(project_id)
                        .integer(seq)
                        .optional_real(cycle.evaluation.apfd)
                        .optional_real(cycle.evaluation.apfdc)
                        .optional_real(cycle.evaluation.nrpa)
                        .text(to_string(cycle.evaluation.source))
                        .optional_real(cycle.evaluation.first_failure_seconds)
                        .optional_text(baseline ? std::optional<std::string>(baseline->name) : std::nullopt)
                        .optional_real(b.apfd)
                        .optional_real(b.apfdc)
                        .optional_real(b.nrpa)
                        .optional_real(b.first_failure_seconds)
                        .optional_text(cycle.evaluation.change_moved_order
                                           ? std::optional<std::string>(*cycle.evaluation.change_moved_order ? "1" : "0")
                                           : std::nullopt),
                    "writing the evaluation"});
  }
  if (const auto& d = cycle.evaluation.detection) {
    rows.push_back({"INSERT INTO cycle_detections (cycle_id, cycle_seconds, qprio, baseline, optimal, ran_everything)"
                    " SELECT id, $3::float8, $4, $5, $6, $7::boolean FROM cycles WHERE project_id = $1 AND seq = $2",
                    PgParams()
                        .integer(project_id)
                        .integer(seq)
                        .real(d->cycle_seconds)
                        .text(nlohmann::json(d->qprio).dump())
                        .text(nlohmann::json(d->baseline).dump())
                        .text(nlohmann::json(d->optimal).dump())
                        .text(d->ran_everything ? "true" : "false"),
                    "writing the detection points"});
  }
  rows.push_back({"COMMIT", PgParams(), "committing the cycle"});
  const std::vector<PgResult> written = c.exec_pipeline(rows);
  // A COMMIT of a transaction that failed is a ROLLBACK; none did (exec_pipeline threw), so it committed.
  transaction.committed_in_pipeline();
  if ((cached > 0 && written[known_statement].affected() != static_cast<std::int64_t>(cached)) ||
      (uncached > 0 && written[unknown_statement].rows() != static_cast<int>(uncached))) {
    // Unreachable in practice (a test named twice fails the statement itself); kept as the invariant.
    throw StoreError(StoreErrorKind::constraint, "cycle '" + cycle.cycle_id + "': " + std::to_string(cycle.results.size()) +
                                                     " results but not as many rows written");
  }
  if (uncached > 0) {
    // Committed: the ids the statement resolved may be trusted by the next commits.
    const PgResult& resolved = written[unknown_statement];
    std::vector<std::string_view> names;
    std::vector<std::int64_t> ids;
    names.reserve(uncached);
    ids.reserve(uncached);
    for (int i = 0; i < resolved.rows(); ++i) {
      ids.push_back(resolved.integer(i, 0));
      names.push_back(resolved.text(i, 1));
    }
    test_ids_.remember(cache_key, names, ids);
  }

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

void PostgresStore::save_served_order(std::string_view project, std::string_view cycle_id,
                                      std::span<const std::string> order, std::uint64_t model_version,
                                      std::span<const std::string> changed_files) {
  if (project.empty()) invalid("project name is empty");
  if (cycle_id.empty()) invalid("cycle id is empty");
  nlohmann::json array = nlohmann::json::array();
  for (const auto& name : order) array.push_back(name);
  const std::string order_json = dump_batch(array, "served order for cycle '" + std::string(cycle_id) + "'");
  const std::optional<std::string> files_json =
      file_list_column(changed_files, "changed files of the served order for cycle '" + std::string(cycle_id) + "'");
  const std::int64_t now = now_ms();
  auto c = queries_.acquire();
  PgTransaction transaction(*c, PgTransactionMode::write);
  const std::int64_t project_id = ensure_project_row(*c, project, now);
  c->exec(
      "INSERT INTO served_orders (project_id, client_id, test_order, model_version, created_at, changed_files)"
      " VALUES ($1, $2, $3, $4, $5, $6)"
      " ON CONFLICT (project_id, client_id) DO UPDATE SET test_order = excluded.test_order,"
      "   model_version = excluded.model_version, created_at = excluded.created_at,"
      "   changed_files = excluded.changed_files",
      PgParams()
          .integer(project_id)
          .text(cycle_id)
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
  const auto newest = static_cast<std::uint64_t>(
      c.exec("SELECT COALESCE(MAX(seq), 0) FROM cycles WHERE project_id = $1", PgParams().integer(*project_id),
             "reading the newest cycle")
          .integer(0, 0));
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

bool PostgresStore::replace_model_and_histories(std::string_view project, std::uint64_t expected_version,
                                                const ModelRecord& model,
                                                const std::vector<TestHistoryRecord>& histories) {
  const std::string histories_json = dump_batch(history_batch(histories, true), "rebuilt histories");
  const std::int64_t now = now_ms();
  auto lease = queries_.acquire();
  pg::PgConnection& c = *lease;
  PgTransaction transaction(c, PgTransactionMode::write);
  const auto project_id = pg::find_project_id(c, project);
  if (!project_id) return false;
  lock_project_row(c, *project_id);
  if (stored_model_version(c, *project_id) != expected_version) return false;
  // Each history row's seen_seq (schema 2) goes back to its tests row first: the rows are replaced
  // below, and the tests row then keeps the last-seen cycle.
  c.exec("UPDATE tests t SET last_seen_seq = f.seen_seq FROM test_histories f"
         " WHERE f.test_id = t.id AND t.project_id = $1 AND f.seen_seq > t.last_seen_seq",
         PgParams().integer(*project_id), "keeping the tests' last-seen cycles");
  c.exec("DELETE FROM test_histories WHERE test_id IN (SELECT id FROM tests WHERE project_id = $1)",
         PgParams().integer(*project_id), "removing the old histories");
  const PgResult written = c.exec(
      "WITH x AS (SELECT * FROM json_to_recordset($2::json)"
      "             AS x(t text, h text, r bigint, v text, e float8, s bigint, m bigint))"
      " INSERT INTO test_histories (test_id, history, runs, last_verdict, last_seen_seq, expected_duration, updated_at,"
      "                             model_id)"
      " SELECT t.id, decode(x.h, 'hex'), x.r, x.v, x.s, x.e, $3, x.m FROM x JOIN tests t ON t.project_id = $1 AND t.name = x.t",
      PgParams().integer(*project_id).text(histories_json).integer(now), "writing the rebuilt histories");
  if (written.affected() != static_cast<std::int64_t>(histories.size())) {
    throw StoreError(StoreErrorKind::invalid_argument,
                     "a rebuilt history names a test which project '" + std::string(project) + "' does not have");
  }
  replace_model(c, *project_id, model, now);
  transaction.commit();
  return true;
}

}  // namespace qprio::store
