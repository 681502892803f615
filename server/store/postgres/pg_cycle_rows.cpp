#include "server/store/postgres/pg_cycle_rows.h"

#include <string>
#include <string_view>
#include <utility>

#include <nlohmann/json.hpp>

#include "server/store/history_positions.h"
#include "server/store/postgres/pg_rows.h"
#include "server/store/revision_disagreements.h"
#include "server/store/shared_statements.h"
#include "server/store/verdict_text.h"

namespace qprio::store::pg {

namespace {

// The new cycle's row id, for statements that write rows referring to it ($1 project, $2 seq).
constexpr std::string_view kThisCycle = "(SELECT id FROM cycles WHERE project_id = $1 AND seq = $2)";

PgStatement cycle_row(const NewCycle& cycle, const CycleColumns& columns, const PgCycleKey& key) {
  PgParams params;
  params.integer(key.project_id)
      .integer(key.seq)
      .text(cycle.client_id)
      .text(cycle.content_hash)
      .integer(cycle.tests)
      .integer(cycle.failures)
      .integer(static_cast<std::int64_t>(cycle.model.version))
      .integer(key.now)
      .optional_text(cycle.revision)
      .optional_text(columns.changed_files)
      .integer(static_cast<std::int64_t>(cycle.changed_files.size()))
      .optional_text(columns.change_failures)
      .optional_text(columns.executed_order);
  // NULL on a checkpoint cycle (NewCycle::model_delta).
  if (cycle.model_delta.empty()) {
    params.null();
  } else {
    params.bytes(cycle.model_delta);
  }
  return {"INSERT INTO cycles (project_id, client_id, seq, content_hash, tests, failures, model_version,"
          " created_at, revision, changed_files, changed_file_count, change_failures, executed_order, model_delta)"
          " VALUES ($1, $3, $2, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14)",
          std::move(params), "writing the cycle"};
}

// The parameters of the results whose test id is cached (`by_id`: keyed by id) or not (keyed by name).
PgParams result_params(const NewCycle& cycle, const CycleTestIds& ids, const PgCycleKey& key, bool by_id) {
  ArrayLiteral keys, verdicts, durations, flaky, runs, runs_before;
  for (std::size_t k = 0; k < cycle.results.size(); ++k) {
    if ((ids.results()[k] != 0) != by_id) continue;
    const auto& r = cycle.results[k];
    if (by_id) {
      keys.integer(ids.results()[k]);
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
  params.integer(key.project_id)
      .integer(key.seq)
      .text(keys.str())
      .text(verdicts.str())
      .text(durations.str())
      .text(flaky.str())
      .text(runs.str())
      .text(runs_before.str());
  return params;
}

const std::string kInsertResults =
    "INSERT INTO results (cycle_id, test_id, verdict, duration, flaky, runs, runs_before) SELECT " + std::string(kThisCycle);

PgStatement results_by_id(const NewCycle& cycle, const CycleTestIds& ids, const PgCycleKey& key) {
  return {"WITH x AS (SELECT * FROM unnest($3::bigint[], $4::text[], $5::float8[], $6::smallint[],"
          "                                $7::integer[], $8::bigint[]) AS x(i, v, d, f, r, b)) " +
              kInsertResults + ", x.i, x.v, x.d, x.f, x.r, x.b FROM x",
          result_params(cycle, ids, key, true), "writing the results"};
}

// Tests rows are only read (snapshot of the statement's start) or inserted (RETURNING), never updated:
// each name gets exactly one id, from `added` or from the existing rows. A commit rewrites no tests row
// of a test with a history in the cycle: its last-seen cycle is the history row's seen_seq (schema 2).
PgStatement results_by_name(const NewCycle& cycle, const CycleTestIds& ids, const PgCycleKey& key) {
  return {"WITH x AS (SELECT * FROM unnest($3::text[], $4::text[], $5::float8[], $6::smallint[],"
          "                                $7::integer[], $8::bigint[]) AS x(t, v, d, f, r, b)),"
          " added AS (INSERT INTO tests (project_id, name, first_seen_seq, last_seen_seq)"
          "             SELECT $1, x.t, $2, $2 FROM x ON CONFLICT (project_id, name) DO NOTHING"
          "           RETURNING id, name),"
          " ids AS (SELECT id, name FROM added"
          "         UNION ALL SELECT t.id, t.name FROM tests t JOIN x ON t.project_id = $1 AND t.name = x.t),"
          " written AS (" +
              kInsertResults +
              ", ids.id, x.v, x.d, x.f, x.r, x.b"
              "               FROM x JOIN ids ON ids.name = x.t)"
              " SELECT id, name FROM ids",
          result_params(cycle, ids, key, false), "writing the results"};
}

// The results of the earlier cycles of the revision (cycle id, seq, test id, verdict), for the rule the
// commit decides in memory (revision_disagreements.h) once they are read.
PgStatement earlier_results(const std::string& revision, const PgCycleKey& key) {
  static const std::string sql = "SELECT o.id, o.seq, r.test_id, r.verdict FROM (" +
                                 earlier_cycles_of_revision_sql(SqlDialect::postgres) +
                                 ") o JOIN results r ON r.cycle_id = o.id";
  return {sql, PgParams().integer(key.project_id).integer(key.seq).text(revision).integer(kRevisionCyclesCompared),
          "reading the earlier cycles of the revision"};
}

// A result without a history in this cycle (which the daemon never sends) marks its tests row.
std::optional<PgStatement> mark_seen(const NewCycle& cycle, const CycleTestIds& ids, const PgCycleKey& key) {
  const std::vector<std::size_t> unmarked = results_without_history(cycle, ids.history_results());
  if (unmarked.empty()) return std::nullopt;
  ArrayLiteral names;
  for (const std::size_t k : unmarked) names.text(cycle.results[k].test);
  return PgStatement{"UPDATE tests SET last_seen_seq = $2 WHERE project_id = $1 AND name = ANY($3::text[])",
                     PgParams().integer(key.project_id).integer(key.seq).text(names.str()), "marking tests seen"};
}

// A history for a test without a result in this cycle, not cached, creates the test without making it
// "seen" in this cycle (last_seen_seq 0, seen_seq kept), as in SQLite.
std::optional<PgStatement> history_tests(const NewCycle& cycle, const CycleTestIds& ids, const PgCycleKey& key) {
  ArrayLiteral names;
  bool any = false;
  for (std::size_t k = 0; k < cycle.histories.size(); ++k) {
    if (ids.history_results()[k] != kNoResult || ids.histories()[k] != 0) continue;
    names.text(cycle.histories[k].test);
    any = true;
  }
  if (!any) return std::nullopt;
  return PgStatement{"INSERT INTO tests (project_id, name, first_seen_seq, last_seen_seq)"
                     " SELECT $1, t, $2, 0 FROM unnest($3::text[]) t ON CONFLICT (project_id, name) DO NOTHING",
                     PgParams().integer(key.project_id).integer(key.seq).text(names.str()),
                     "creating tests of histories"};
}

// The parameters of the histories by id (`by_id`) or by name: each one's slice of `blobs` (offset,
// length), its columns, and whether it has a result in this cycle (seen_seq becomes the cycle's seq).
PgParams history_params(const NewCycle& cycle, const CycleTestIds& ids, std::span<const std::uint8_t> blobs,
                        const PgCycleKey& key, bool by_id) {
  ArrayLiteral keys, offsets, lengths, runs, last_verdicts, expected, seen, model_ids;
  std::size_t offset = 0;
  for (std::size_t k = 0; k < cycle.histories.size(); ++k) {
    const auto& h = cycle.histories[k];
    const std::size_t at = offset;
    offset += h.history.size();
    if ((ids.histories()[k] != 0) != by_id) continue;
    if (by_id) {
      keys.integer(ids.histories()[k]);
    } else {
      keys.text(h.test);
    }
    offsets.integer(static_cast<std::int64_t>(at) + 1);  // substring counts from 1
    lengths.integer(static_cast<std::int64_t>(h.history.size()));
    runs.integer(static_cast<std::int64_t>(h.runs));
    if (h.last_verdict) {
      last_verdicts.text(verdict_column(*h.last_verdict));
    } else {
      last_verdicts.null();
    }
    expected.real(h.expected_duration);
    seen.integer(ids.history_results()[k] != kNoResult ? 1 : 0);
    model_ids.integer(static_cast<std::int64_t>(h.model_id));
  }
  PgParams params;
  if (!by_id) params.integer(key.project_id);  // $1 is the project only in the by-name form
  params.integer(key.seq).bytes(blobs).integer(key.now);
  for (const ArrayLiteral* column : {&keys, &offsets, &lengths, &runs, &last_verdicts, &expected, &seen, &model_ids}) {
    params.text(column->str());
  }
  return params;
}

constexpr std::string_view kInsertHistories =
    "INSERT INTO test_histories (test_id, history, runs, last_verdict, last_seen_seq, expected_duration,"
    "                            updated_at, seen_seq, model_id)";
constexpr std::string_view kUpsertHistories =
    " ON CONFLICT (test_id) DO UPDATE SET history = excluded.history, runs = excluded.runs,"
    "   last_verdict = excluded.last_verdict, last_seen_seq = excluded.last_seen_seq,"
    "   expected_duration = excluded.expected_duration, updated_at = excluded.updated_at,"
    "   seen_seq = GREATEST(test_histories.seen_seq, excluded.seen_seq), model_id = excluded.model_id";

PgStatement histories_by_id(const NewCycle& cycle, const CycleTestIds& ids, std::span<const std::uint8_t> blobs,
                            const PgCycleKey& key) {
  return {std::string(kInsertHistories) +
              " SELECT x.i, substring($2::bytea FROM x.o FOR x.n), x.r, x.v, $1, x.e, $3, x.s * $1, x.m"
              "   FROM unnest($4::bigint[], $5::integer[], $6::integer[], $7::bigint[], $8::text[],"
              "               $9::float8[], $10::bigint[], $11::bigint[]) AS x(i, o, n, r, v, e, s, m)" +
              std::string(kUpsertHistories),
          history_params(cycle, ids, blobs, key, true), "writing the histories"};
}

// By name, after the statements before it created the tests.
PgStatement histories_by_name(const NewCycle& cycle, const CycleTestIds& ids, std::span<const std::uint8_t> blobs,
                              const PgCycleKey& key) {
  return {std::string(kInsertHistories) +
              " SELECT t.id, substring($3::bytea FROM x.o FOR x.n), x.r, x.v, $2, x.e, $4, x.s * $2, x.m"
              "   FROM unnest($5::text[], $6::integer[], $7::integer[], $8::bigint[], $9::text[],"
              "               $10::float8[], $11::bigint[], $12::bigint[]) AS x(t, o, n, r, v, e, s, m)"
              "   JOIN tests t ON t.project_id = $1 AND t.name = x.t" +
              std::string(kUpsertHistories),
          history_params(cycle, ids, blobs, key, false), "writing the histories"};
}

PgStatement evaluation(const Evaluation& e, const PgCycleKey& key) {
  const OrderScores none;
  const OrderScores& b = e.baseline ? e.baseline->scores : none;
  return {"INSERT INTO evaluations (cycle_id, apfd, apfdc, nrpa, source, first_failure_seconds, baseline,"
          " baseline_apfd, baseline_apfdc, baseline_nrpa, baseline_first_failure_seconds, change_moved_order)"
          " SELECT id, $3::float8, $4::float8, $5::float8, $6, $7::float8, $8, $9::float8, $10::float8,"
          "        $11::float8, $12::float8, $13::smallint"
          "   FROM cycles WHERE project_id = $1 AND seq = $2",
          PgParams()
              .integer(key.project_id)
              .integer(key.seq)
              .optional_real(e.apfd)
              .optional_real(e.apfdc)
              .optional_real(e.nrpa)
              .text(to_string(e.source))
              .optional_real(e.first_failure_seconds)
              .optional_text(e.baseline ? std::optional<std::string>(e.baseline->name) : std::nullopt)
              .optional_real(b.apfd)
              .optional_real(b.apfdc)
              .optional_real(b.nrpa)
              .optional_real(b.first_failure_seconds)
              .optional_text(e.change_moved_order ? std::optional<std::string>(*e.change_moved_order ? "1" : "0")
                                                  : std::nullopt),
          "writing the evaluation"};
}

PgStatement detection(const DetectionPoints& d, const PgCycleKey& key) {
  return {"INSERT INTO cycle_detections (cycle_id, cycle_seconds, qprio, baseline, optimal, ran_everything)"
          " SELECT id, $3::float8, $4, $5, $6, $7::boolean FROM cycles WHERE project_id = $1 AND seq = $2",
          PgParams()
              .integer(key.project_id)
              .integer(key.seq)
              .real(d.cycle_seconds)
              .text(nlohmann::json(d.qprio).dump())
              .text(nlohmann::json(d.baseline).dump())
              .text(nlohmann::json(d.optimal).dump())
              .text(d.ran_everything ? "true" : "false"),
          "writing the detection points"};
}

PgStatement commit() { return {"COMMIT", PgParams(), "committing the cycle"}; }

// The model row; the model's checkpoint as of this cycle unless the cycle carries a delta (then the
// stored checkpoint stays, NewCycle::model_delta), after clearing the deltas it supersedes; and the change
// evidence's checkpoint as of this cycle when the cycle carries one.
void add_model(std::vector<PgStatement>& rows, const NewCycle& cycle, const PgCycleKey& key) {
  static const std::string model_sql = upsert_model_sql(SqlDialect::postgres);
  static const std::string clear_sql = clear_superseded_deltas_sql(SqlDialect::postgres);
  static const std::string checkpoint_sql = upsert_model_checkpoint_sql(SqlDialect::postgres);
  static const std::string evidence_sql = upsert_change_evidence_sql(SqlDialect::postgres);
  const ModelRecord& model = cycle.model;
  rows.push_back({model_sql, model_params(key.project_id, model, key.now), "writing the model"});
  if (cycle.model_delta.empty()) {
    // In this order: the clearing finds the superseded cycles by the old checkpoint's seq.
    rows.push_back({clear_sql, PgParams().integer(key.project_id), "clearing the superseded model deltas"});
    rows.push_back({checkpoint_sql, model_checkpoint_params(key.project_id, model, key.seq, key.now),
                    "writing the model checkpoint"});
  }
  if (model.change_evidence.empty()) return;
  rows.push_back({evidence_sql, PgParams().integer(key.project_id).bytes(model.change_evidence).integer(key.seq).integer(key.now),
                  "writing the change evidence"});
}

}  // namespace

PgCycleStatements cycle_statements(const NewCycle& cycle, const CycleColumns& columns, const CycleTestIds& ids,
                                   std::span<const std::uint8_t> history_blobs, const PgCycleKey& key) {
  PgCycleStatements out;
  auto& rows = out.statements;
  rows.push_back(cycle_row(cycle, columns, key));
  if (ids.cached_results() > 0) {
    out.results_by_id = rows.size();
    rows.push_back(results_by_id(cycle, ids, key));
  }
  if (ids.cached_results() < cycle.results.size()) {
    out.results_by_name = rows.size();
    rows.push_back(results_by_name(cycle, ids, key));
  }
  if (auto s = mark_seen(cycle, ids, key)) rows.push_back(std::move(*s));
  if (auto s = history_tests(cycle, ids, key)) rows.push_back(std::move(*s));
  const std::size_t known_histories = ids.known_histories();
  if (known_histories > 0) rows.push_back(histories_by_id(cycle, ids, history_blobs, key));
  if (known_histories < cycle.histories.size()) rows.push_back(histories_by_name(cycle, ids, history_blobs, key));
  add_model(rows, cycle, key);
  rows.push_back(evaluation(cycle.evaluation, key));
  if (cycle.evaluation.detection) rows.push_back(detection(*cycle.evaluation.detection, key));
  if (cycle.revision) {
    out.earlier_results = rows.size();
    rows.push_back(earlier_results(*cycle.revision, key));
  } else {
    rows.push_back(commit());
  }
  return out;
}

std::vector<PgStatement> revision_statements(const std::vector<RevisionDisagreement>& found, const PgCycleKey& key) {
  std::vector<PgStatement> rows;
  if (!found.empty()) {
    ArrayLiteral tests, others;
    for (const RevisionDisagreement& d : found) {
      tests.integer(d.test_id);
      others.integer(d.other_cycle_id);
    }
    rows.push_back({"INSERT INTO revision_disagreements (cycle_id, test_id, other_cycle_id)"
                    " SELECT " + std::string(kThisCycle) + ", x.t, x.o FROM unnest($3::bigint[], $4::bigint[]) AS x(t, o)",
                    PgParams().integer(key.project_id).integer(key.seq).text(tests.str()).text(others.str()),
                    "recording revision disagreements"});
  }
  rows.push_back(commit());
  return rows;
}

RevisionDisagreements decide_revision_disagreements(const NewCycle& cycle, const CycleTestIds& ids,
                                                    const PgResult& earlier) {
  RevisionDisagreements rule(cycle, ids.results());
  for (int i = 0; i < earlier.rows(); ++i) {
    rule.ran_before(earlier.integer(i, 2), verdict_from_column(earlier.text(i, 3)),
                    static_cast<std::uint64_t>(earlier.integer(i, 1)), earlier.integer(i, 0));
  }
  return rule;
}

Blob concatenated_histories(const NewCycle& cycle) {
  std::size_t total = 0;
  for (const auto& h : cycle.histories) total += h.history.size();
  Blob all;
  // (A buffer beyond 1 GB, or offsets beyond integer, are refused by the server: invalid_argument.)
  all.reserve(total);
  for (const auto& h : cycle.histories) all.insert(all.end(), h.history.begin(), h.history.end());
  return all;
}

}  // namespace qprio::store::pg
