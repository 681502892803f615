#include "bench/row_by_row_writer.h"

#include <optional>
#include <string>
#include <string_view>

#include "server/store/sqlite/cycle_row.h"
#include "server/store/sqlite/transaction.h"
#include "server/store/verdict_text.h"

namespace qprio::store {

namespace {

// One autocommitted statement: BEGIN, prepare, step, finalize, COMMIT.
template <typename Bind>
std::int64_t one_row(Connection& c, std::string_view sql, Bind bind) {
  Transaction transaction(c);
  std::int64_t returned = 0;
  {
    Statement s = c.prepare(sql);
    bind(s);
    if (s.step()) {
      returned = s.column_int(0);
      s.run();  // only after a row: stepping a finished statement would execute it again
    }
  }
  transaction.commit();
  return returned;
}

void write_result(Connection& c, std::int64_t project_id, std::int64_t seq, std::int64_t cycle_row,
                  const ResultRecord& r) {
  std::int64_t test_id = one_row(c, "SELECT id FROM tests WHERE project_id = ?1 AND name = ?2",
                                 [&](Statement& s) { s.bind_int(1, project_id).bind_text(2, r.test); });
  if (test_id == 0) {
    one_row(c, "INSERT INTO tests (project_id, name, first_seen_seq, last_seen_seq) VALUES (?1, ?2, ?3, ?3)",
            [&](Statement& s) { s.bind_int(1, project_id).bind_text(2, r.test).bind_int(3, seq); });
    test_id = c.last_insert_rowid();
  }
  one_row(c, "UPDATE tests SET last_seen_seq = ?2 WHERE id = ?1",
          [&](Statement& s) { s.bind_int(1, test_id).bind_int(2, seq); });
  one_row(c, "INSERT INTO results (cycle_id, test_id, verdict, duration, flaky, runs) VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
          [&](Statement& s) {
            s.bind_int(1, cycle_row)
                .bind_int(2, test_id)
                .bind_text(3, verdict_column(r.verdict))
                .bind_double(4, r.duration)
                .bind_int(5, r.flaky ? 1 : 0)
                .bind_int(6, r.runs);
          });
}

void write_history(Connection& c, std::int64_t project_id, std::int64_t seq, const TestHistoryRecord& f) {
  one_row(c,
          "INSERT INTO test_histories (test_id, history, runs, last_verdict, last_seen_seq, expected_duration, updated_at)"
          " VALUES ((SELECT id FROM tests WHERE project_id = ?1 AND name = ?2), ?3, ?4, ?5, ?6, ?7, 0)"
          " ON CONFLICT (test_id) DO UPDATE SET history = excluded.history, runs = excluded.runs,"
          "   last_verdict = excluded.last_verdict, last_seen_seq = excluded.last_seen_seq,"
          "   expected_duration = excluded.expected_duration",
          [&](Statement& s) {
            s.bind_int(1, project_id).bind_text(2, f.test).bind_blob(3, f.history).bind_int(4, static_cast<std::int64_t>(f.runs));
            s.bind_optional_text(5, f.last_verdict ? std::optional<std::string_view>(verdict_column(*f.last_verdict))
                                                   : std::nullopt);
            s.bind_int(6, seq).bind_double(7, f.expected_duration);
          });
}

// The models row, and on a cycle without a delta the checkpoint as of it, after clearing the deltas it
// supersedes (as Store::commit_cycle, NewCycle::model_delta).
void write_model_and_evaluation(Connection& c, std::int64_t project_id, std::int64_t seq, std::int64_t cycle_row,
                                const NewCycle& cycle) {
  one_row(c,
          "INSERT INTO models (project_id, version, hyperparameters, cycles_seen, updated_at)"
          " VALUES (?1, ?2, ?3, ?4, 0)"
          " ON CONFLICT (project_id) DO UPDATE SET version = excluded.version,"
          "   hyperparameters = excluded.hyperparameters, cycles_seen = excluded.cycles_seen",
          [&](Statement& s) {
            s.bind_int(1, project_id)
                .bind_int(2, static_cast<std::int64_t>(cycle.model.version))
                .bind_text(3, cycle.model.hyperparameters)
                .bind_int(4, static_cast<std::int64_t>(cycle.model.cycles_seen));
          });
  if (cycle.model_delta.empty()) {
    one_row(c,
            "UPDATE cycles SET model_delta = NULL WHERE project_id = ?1"
            " AND seq > COALESCE((SELECT seq FROM model_checkpoints WHERE project_id = ?1), 0) AND model_delta IS NOT NULL",
            [&](Statement& s) { s.bind_int(1, project_id); });
    one_row(c,
            "INSERT INTO model_checkpoints (project_id, model_blob, version, seq, updated_at) VALUES (?1, ?2, ?3, ?4, 0)"
            " ON CONFLICT (project_id) DO UPDATE SET model_blob = excluded.model_blob, version = excluded.version,"
            "   seq = excluded.seq",
            [&](Statement& s) {
              s.bind_int(1, project_id)
                  .bind_blob(2, cycle.model.model_blob)
                  .bind_int(3, static_cast<std::int64_t>(cycle.model.version))
                  .bind_int(4, seq);
            });
  }
  one_row(c, "INSERT INTO evaluations (cycle_id, apfd, apfdc, nrpa, source) VALUES (?1, ?2, ?3, ?4, ?5)",
          [&](Statement& s) {
            s.bind_int(1, cycle_row)
                .bind_optional_double(2, cycle.evaluation.apfd)
                .bind_optional_double(3, cycle.evaluation.apfdc)
                .bind_optional_double(4, cycle.evaluation.nrpa)
                .bind_text(5, to_string(cycle.evaluation.source));
          });
}

}  // namespace

void write_cycle_row_by_row(Connection& c, const NewCycle& cycle) {
  one_row(c, "INSERT INTO projects (name, created_at) VALUES (?1, 0) ON CONFLICT (name) DO NOTHING",
          [&](Statement& s) { s.bind_text(1, cycle.project); });
  const std::int64_t project_id = *find_project_id(c, cycle.project);
  const std::int64_t seq = one_row(c, "SELECT COALESCE(MAX(seq), 0) + 1 FROM cycles WHERE project_id = ?1",
                                   [&](Statement& s) { s.bind_int(1, project_id); });
  one_row(
      c,
      "INSERT INTO cycles (project_id, client_id, seq, content_hash, tests, failures, model_version, created_at,"
      " model_delta) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, 0, ?8)",
      [&](Statement& s) {
        s.bind_int(1, project_id)
            .bind_text(2, cycle.client_id)
            .bind_int(3, seq)
            .bind_text(4, cycle.content_hash)
            .bind_int(5, cycle.tests)
            .bind_int(6, cycle.failures)
            .bind_int(7, static_cast<std::int64_t>(cycle.model.version));
        if (cycle.model_delta.empty()) {
          s.bind_null(8);
        } else {
          s.bind_blob(8, cycle.model_delta);
        }
      });
  const std::int64_t cycle_row = c.last_insert_rowid();
  for (const auto& r : cycle.results) write_result(c, project_id, seq, cycle_row, r);
  for (const auto& f : cycle.histories) write_history(c, project_id, seq, f);
  write_model_and_evaluation(c, project_id, seq, cycle_row, cycle);
}

}  // namespace qprio::store
