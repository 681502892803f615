// Store's writes: each one transaction on the writer connection, under the writer mutex.
#include <chrono>
#include <cmath>
#include <string>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/store/cycle_row.h"
#include "server/store/store.h"
#include "server/store/transaction.h"
#include "server/store/verdict_text.h"

namespace qprio::store {

namespace {

std::int64_t now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

[[noreturn]] void invalid(const std::string& message) { throw StoreError(StoreErrorKind::invalid_argument, message); }

// SQLite stores NaN as NULL and accepts infinity in REAL columns, so the CHECK constraints cannot
// see them: they are refused here, before the transaction starts.
void require_finite(double value, std::string_view what, std::string_view test) {
  if (!std::isfinite(value)) invalid(std::string(what) + " of test '" + std::string(test) + "' is not finite");
}

void require_metric(const std::optional<double>& value, std::string_view name) {
  if (value && !std::isfinite(*value)) invalid("evaluation " + std::string(name) + " is not finite");
}

void validate(const NewCycle& cycle) {
  if (cycle.project.empty()) invalid("project name is empty");
  if (cycle.cycle_id.empty()) invalid("cycle id is empty");
  if (cycle.revision && (cycle.revision->empty() || cycle.revision->size() > 256))
    invalid("revision of cycle '" + cycle.cycle_id + "' must be 1 to 256 bytes");
  std::uint32_t failing = 0;
  for (const auto& r : cycle.results) {
    require_finite(r.duration, "duration", r.test);
    if (tcp::is_failure(r.verdict)) ++failing;
  }
  // The project summary's failure count sums this column, so it must agree with the results.
  if (failing != cycle.failures) {
    invalid("cycle '" + cycle.cycle_id + "' declares " + std::to_string(cycle.failures) + " failures but its results hold " +
            std::to_string(failing));
  }
  for (const auto& f : cycle.histories) require_finite(f.expected_duration, "expected duration", f.test);
  require_metric(cycle.evaluation.apfd, "apfd");
  require_metric(cycle.evaluation.apfdc, "apfdc");
  require_metric(cycle.evaluation.nrpa, "nrpa");
  require_metric(cycle.evaluation.first_failure_seconds, "first_failure_seconds");
  if (const auto& b = cycle.evaluation.baseline) {
    if (b->name.empty()) invalid("evaluation baseline has no name");
    require_metric(b->scores.apfd, "baseline_apfd");
    require_metric(b->scores.apfdc, "baseline_apfdc");
    require_metric(b->scores.nrpa, "baseline_nrpa");
    require_metric(b->scores.first_failure_seconds, "baseline_first_failure_seconds");
  }
  if (const auto& d = cycle.evaluation.detection) {
    if (!std::isfinite(d->cycle_seconds) || d->cycle_seconds < 0) invalid("detection cycle_seconds is not finite and >= 0");
    for (const auto* shares : {&d->qprio, &d->baseline, &d->optimal}) {
      for (double x : *shares) {
        if (!std::isfinite(x) || x < 0 || x > 1) invalid("detection share outside [0, 1]");
      }
    }
  }
}

std::int64_t ensure_project_row(Connection& writer, std::string_view project, std::int64_t now) {
  {
    auto insert = writer.cached("INSERT INTO projects (name, created_at) VALUES (?1, ?2) ON CONFLICT (name) DO NOTHING");
    insert->bind_text(1, project).bind_int(2, now);
    insert->run();
  }
  return *find_project_id(writer, project);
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

void bind_optional(Statement& s, int index, const std::optional<double>& value) {
  if (value) {
    s.bind_double(index, *value);
  } else {
    s.bind_null(index);
  }
}

}  // namespace

std::int64_t Store::ensure_project(std::string_view project) {
  if (project.empty()) invalid("project name is empty");
  std::lock_guard lock(writer_mutex_);
  Transaction transaction(writer_);
  const auto id = ensure_project_row(writer_, project, now_ms());
  transaction.commit();
  return id;
}

CommitOutcome Store::commit_cycle(const NewCycle& cycle) {
  validate(cycle);
  const std::int64_t now = now_ms();
  std::lock_guard lock(writer_mutex_);
  Transaction transaction(writer_);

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
        " revision) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9)");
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
    s->run();
    cycle_row = writer_.last_insert_rowid();
  }

  // Test ids of this cycle, so feature upserts need no second lookup. Plain SELECT / UPDATE /
  // INSERT instead of an UPSERT ... RETURNING: SQLite buffers RETURNING rows in an ephemeral table
  // per execution, which made that form about ten times slower per row.
  std::unordered_map<std::string_view, std::int64_t> test_ids;
  test_ids.reserve(cycle.results.size() + cycle.histories.size());
  auto find_test = writer_.cached("SELECT id FROM tests WHERE project_id = ?1 AND name = ?2");
  auto add_test = writer_.cached(
      "INSERT INTO tests (project_id, name, first_seen_seq, last_seen_seq) VALUES (?1, ?2, ?3, ?4)");
  // `seen_seq` 0 keeps an existing test's last_seen_seq (a feature without a result this cycle).
  const auto test_id_of = [&](std::string_view name, std::int64_t seen_seq) -> std::int64_t {
    find_test->bind_int(1, project_id).bind_text(2, name);
    const bool exists = find_test->step();
    const std::int64_t existing = exists ? find_test->column_int(0) : 0;
    find_test->reset();
    if (exists) return existing;
    add_test->bind_int(1, project_id).bind_text(2, name).bind_int(3, seq).bind_int(4, seen_seq);
    add_test->run();
    add_test->reset();
    return writer_.last_insert_rowid();
  };
  {
    auto mark_seen = writer_.cached("UPDATE tests SET last_seen_seq = ?2 WHERE id = ?1");
    auto insert_result = writer_.cached(
        "INSERT INTO results (cycle_id, test_id, verdict, duration, flaky, runs, runs_before)"
        " VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)");
    for (const auto& r : cycle.results) {
      const std::int64_t test_id = test_id_of(r.test, seq);
      mark_seen->bind_int(1, test_id).bind_int(2, seq);
      mark_seen->run();
      mark_seen->reset();
      test_ids.emplace(r.test, test_id);

      insert_result->bind_int(1, cycle_row)
          .bind_int(2, test_id)
          .bind_text(3, verdict_column(r.verdict))
          .bind_double(4, r.duration)
          .bind_int(5, r.flaky ? 1 : 0)
          .bind_int(6, r.runs);
      if (r.runs_before) {
        insert_result->bind_int(7, static_cast<std::int64_t>(*r.runs_before));
      } else {
        insert_result->bind_null(7);
      }
      insert_result->run();
      insert_result->reset();
    }
  }

  if (cycle.revision) record_revision_disagreements(writer_, project_id, cycle_row, *cycle.revision, cycle, test_ids);

  {
    auto upsert_feature = writer_.cached(
        "INSERT INTO test_histories (test_id, history, runs, last_verdict, last_seen_seq, expected_duration, updated_at)"
        " VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)"
        " ON CONFLICT (test_id) DO UPDATE SET history = excluded.history, runs = excluded.runs,"
        "   last_verdict = excluded.last_verdict, last_seen_seq = excluded.last_seen_seq,"
        "   expected_duration = excluded.expected_duration, updated_at = excluded.updated_at");
    for (const auto& f : cycle.histories) {
      const auto it = test_ids.find(f.test);
      // A feature for a test without a result in this cycle creates the test without making it
      // "seen" in this cycle.
      const std::int64_t test_id = it != test_ids.end() ? it->second : test_id_of(f.test, 0);
      upsert_feature->bind_int(1, test_id)
          .bind_blob(2, f.history)
          .bind_int(3, static_cast<std::int64_t>(f.runs))
          .bind_int(5, seq)
          .bind_double(6, f.expected_duration)
          .bind_int(7, now);
      if (f.last_verdict) {
        upsert_feature->bind_text(4, verdict_column(*f.last_verdict));
      } else {
        upsert_feature->bind_null(4);
      }
      upsert_feature->run();
      upsert_feature->reset();
    }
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

  {
    auto s = writer_.cached(
        "INSERT INTO evaluations (cycle_id, apfd, apfdc, nrpa, source, first_failure_seconds, baseline, baseline_apfd,"
        " baseline_apfdc, baseline_nrpa, baseline_first_failure_seconds)"
        " VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)");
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
    s->run();
  }

  if (const auto& d = cycle.evaluation.detection) {
    auto s = writer_.cached(
        "INSERT INTO cycle_detections (cycle_id, cycle_seconds, qprio, baseline, optimal) VALUES (?1, ?2, ?3, ?4, ?5)");
    // bind_text keeps a view: the texts must live until run().
    const std::string qprio = nlohmann::json(d->qprio).dump(), baseline = nlohmann::json(d->baseline).dump(),
                      optimal = nlohmann::json(d->optimal).dump();
    s->bind_int(1, cycle_row).bind_double(2, d->cycle_seconds).bind_text(3, qprio).bind_text(4, baseline).bind_text(5, optimal);
    s->run();
  }

  transaction.commit();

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

void Store::save_served_order(std::string_view project, std::string_view cycle_id, std::span<const std::string> order,
                              std::uint64_t model_version) {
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
  const std::int64_t now = now_ms();
  std::lock_guard lock(writer_mutex_);
  Transaction transaction(writer_);
  const std::int64_t project_id = ensure_project_row(writer_, project, now);
  {
    auto s = writer_.cached(
        "INSERT INTO served_orders (project_id, client_id, test_order, model_version, created_at)"
        " VALUES (?1, ?2, ?3, ?4, ?5)"
        " ON CONFLICT (project_id, client_id) DO UPDATE SET test_order = excluded.test_order,"
        "   model_version = excluded.model_version, created_at = excluded.created_at");
    s->bind_int(1, project_id)
        .bind_text(2, cycle_id)
        .bind_text(3, order_json)
        .bind_int(4, static_cast<std::int64_t>(model_version))
        .bind_int(5, now);
    s->run();
  }
  transaction.commit();
}

bool Store::delete_project(std::string_view project) {
  std::lock_guard lock(writer_mutex_);
  Transaction transaction(writer_);
  bool existed = false;
  {
    auto s = writer_.cached("DELETE FROM projects WHERE name = ?1");
    s->bind_text(1, project);
    s->run();
    existed = writer_.changes() > 0;
  }
  transaction.commit();
  return existed;
}

}  // namespace qprio::store
