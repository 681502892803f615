// The typed rows the store reads and writes: what the daemon hands in and gets back, free of SQL.
// Plain values; no shared state.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/tcp/result.h"
#include "core/util/enum_names.h"

namespace qprio::store {

// Serialized bytes (a qprio::tcp::AgentModel or TestHistory); the store never looks inside.
using Blob = std::vector<std::uint8_t>;

enum class EvaluationSource {
  served,  // the order prioritize served for this cycle id
  model,   // the order the model would have given before training on the cycle
  // The order the runner actually ran (the POST's executed_order, then the served or model order of the
  // results it did not list; schema 10 / PostgreSQL 5).
  executed,
};
inline constexpr auto kEvaluationSourceNames = util::make_enum_names<EvaluationSource>(
    {{EvaluationSource::served, "served"}, {EvaluationSource::model, "model"}, {EvaluationSource::executed, "executed"}});
std::string_view to_string(EvaluationSource source) noexcept;

// One order's scores on one cycle.
struct OrderScores {
  std::optional<double> apfd;   // empty without failures
  std::optional<double> apfdc;  // empty without failures
  std::optional<double> nrpa;
  // Test seconds spent up to and including the first failing test; empty without failures.
  std::optional<double> first_failure_seconds;
};

// The shadow baseline: a simple history rule's order scored on the same cycle.
struct BaselineEvaluation {
  std::string name;  // e.g. "latest_failure"
  OrderScores scores;
};

// When each failure of one cycle was found, for the dashboard's detection curve: per order, the share of
// the cycle's test time spent up to and including each failing test, ascending (skipped tests excluded).
struct DetectionPoints {
  double cycle_seconds = 0.0;  // total test time of the cycle's ranked (non-skipped) tests
  std::vector<double> qprio;     // the evaluated order (executed, else served, else the model's)
  std::vector<double> baseline;  // the shadow baseline's order
  std::vector<double> optimal;   // failing tests first, shortest first
  // Whether the cycle ran everything it was asked about: no served order, or every test of the served
  // order among its results (skipped ones count). Only such cycles show where the first failure falls in
  // the whole order, so a confidence target reads only them (schema 11 / PostgreSQL 6; older rows: true).
  bool ran_everything = true;
};

struct Evaluation {
  std::optional<double> apfd;   // empty without failures
  std::optional<double> apfdc;  // empty without failures
  std::optional<double> nrpa;
  EvaluationSource source = EvaluationSource::model;
  std::optional<double> first_failure_seconds;  // empty without failures (and on rows before schema 4)
  std::optional<BaselineEvaluation> baseline;   // empty on rows written before schema 4
  std::optional<DetectionPoints> detection;     // written when set; not read back with the scores
  // Whether the cycle's changed files moved the evaluated order (cycle_evaluation.h); empty for a cycle
  // without changed files (and on rows before schema 8 / PostgreSQL 3).
  std::optional<bool> change_moved_order;
};

// One test's merged result in one cycle (retries already merged: the names are distinct).
struct ResultRecord {
  std::string test;
  tcp::Verdict verdict = tcp::Verdict::passed;
  double duration = 0.0;  // seconds, finite, >= 0
  bool flaky = false;
  std::uint32_t runs = 1;  // >= 1
  std::optional<std::uint64_t> runs_before = {};  // cycles in which the test ran before this one (schema 5)
};

// A test's rolling history after a cycle (tcp::TestHistory, opaque) plus columns for inspection.
// Not to be confused with user features (tcp::FeatureList), which are posted per result.
struct TestHistoryRecord {
  std::string test;
  Blob history;  // serialized qprio::tcp::TestHistory
  std::uint64_t runs = 0;
  std::optional<tcp::Verdict> last_verdict;
  double expected_duration = 0.0;  // seconds, >= 0
  std::uint64_t last_seen_seq = 0;  // filled by the store on reads; ignored on writes (the cycle's seq)
  // The test's id in the prioritizer that wrote the row (tcp::Prioritizer::TestId, schema 8): the store
  // hands histories back in this order (then by name), so a restored prioritizer gives every test the
  // id it had, which the change evidence's links are keyed by.
  std::uint64_t model_id = 0;
};

struct ModelRecord {
  std::uint64_t version = 0;            // the current model's (the models row), delta cycles included
  // Serialized qprio::tcp::AgentModel (both Q-tables and visits), a checkpoint (table model_checkpoints,
  // schema 12 / PostgreSQL 7): the model as of cycle checkpoint_seq; ProjectState::model_log has the
  // later cycles' deltas. On reads: the stored checkpoint's blob, empty when the project has a models row
  // but no checkpoint (which fails to decode: the repair path). On commit_cycle: written as the checkpoint
  // as of this cycle when NewCycle::model_delta is empty, else left out (the stored checkpoint stays).
  // replace_model_and_histories writes it as the checkpoint as of the newest cycle.
  Blob model_blob;
  std::string hyperparameters = "{}";   // JSON object, kept for inspection
  std::uint64_t cycles_seen = 0;        // qprio::tcp::Prioritizer::cycles_seen() after the cycle
  // Serialized qprio::tcp::ChangeEvidence (table change_evidence, schema 8 / PostgreSQL 3), a checkpoint:
  // it holds what the cycles up to change_evidence_seq taught; ProjectState::change_log has the later
  // ones. On reads: the stored blob, empty when none was stored. On commit_cycle: a blob is the
  // checkpoint as of this cycle (the store sets its seq); empty keeps the stored one and its seq (the
  // cycle's change_failures keep what it taught). replace_model_and_histories writes it as given
  // (empty: none), as of the newest cycle.
  Blob change_evidence;
  std::uint64_t change_evidence_seq = 0;  // filled on reads; ignored on writes
  // The stored checkpoint's model version and the seq of the newest cycle it includes (0: before any
  // cycle, or no checkpoint stored). Filled on reads; ignored on writes (a checkpoint is written with
  // `version` and the seq of the cycle or the newest cycle).
  std::uint64_t checkpoint_version = 0;
  std::uint64_t checkpoint_seq = 0;
};

// What one cycle after the model checkpoint changed in the model (NewCycle::model_delta), for the loader
// to apply onto the checkpoint in seq order.
struct ModelDeltaEntry {
  std::uint64_t seq = 0;
  std::uint64_t model_version = 0;  // the version the cycle's training made (cycles.model_version)
  Blob delta;  // as committed; empty when the row's is NULL (nothing to apply: the loader treats it as damage)
};

// What one cycle after the evidence checkpoint taught the change evidence: its changed files and the
// prioritizer's test ids of its real failures (ChangeEvidence::learn's arguments).
struct ChangeLogEntry {
  std::uint64_t seq = 0;
  std::vector<std::string> changed_files;
  std::vector<std::uint32_t> failures;
};

// Everything one POSTed cycle changes, written by Store::commit_cycle in one transaction.
struct NewCycle {
  std::string project;
  std::string client_id;     // the client's id of the cycle (its "cycle" field), unique per project
  std::string content_hash;  // of the posted request: tells a retry (same) from a conflict (different)
  std::optional<std::string> revision;  // the commit the cycle tested, 1..256 bytes (schema 5)
  // The files the cycle's change touched (repository-relative, sorted, distinct; schema 8): the POST's,
  // else those of the prioritize call that served the cycle's order. Empty: none known.
  std::vector<std::string> changed_files;
  // The prioritizer's test ids (TestHistoryRecord::model_id) of the cycle's real failures, written with
  // changed files: what the cycle taught the change evidence, replayed onto an older checkpoint.
  std::vector<std::uint32_t> change_failures;
  // The order the tests ran as the POST gave it (distinct names of its results; schema 10 / PostgreSQL 5).
  // Empty: not given (a NULL column).
  std::vector<std::string> executed_order;
  std::uint32_t tests = 0;
  std::uint32_t failures = 0;
  std::vector<ResultRecord> results;
  std::vector<TestHistoryRecord> histories;  // upserts, normally one per test of the cycle
  ModelRecord model;                    // the model after training on this cycle
  // What this cycle's training changed in the model, serialized by core (opaque here). Non-empty: kept
  // on the cycle row (cycles.model_delta); the models row is updated (version, hyperparameters,
  // cycles_seen, updated_at) and the stored checkpoint is left as it is (model.model_blob is not
  // written). Empty: model.model_blob is written as the checkpoint as of this cycle (its seq and
  // model.version), whatever it holds, also empty, and the deltas of the cycles after the previous
  // checkpoint are cleared (NULL) in the same transaction: the new checkpoint supersedes them.
  Blob model_delta;
  Evaluation evaluation;
  // When set, the commit fails with StoreErrorKind::stale_version unless the stored model version
  // (0 when the project has none) equals it: the model was trained from what is committed.
  std::optional<std::uint64_t> base_model_version;
};

// A committed cycle: enough to answer a retry with the original 201 body.
struct StoredCycle {
  std::string project;
  std::string client_id;
  std::uint64_t seq = 0;  // 1, 2, ... per project in commit order
  std::string content_hash;
  std::uint32_t tests = 0;
  std::uint32_t failures = 0;
  std::uint64_t model_version = 0;
  std::optional<Evaluation> evaluation;
  std::int64_t created_at_ms = 0;  // Unix time
};

// A committed cycle read back with its merged results, ordered by test name.
struct CycleResults {
  StoredCycle cycle;
  std::vector<ResultRecord> results;
  // Retention (--retain-cycles) removed this cycle's raw results: `results` is empty although the
  // cycle had tests; its counts and evaluation are still stored.
  bool results_pruned = false;
  std::vector<std::string> changed_files;  // as committed (NewCycle::changed_files)
  std::vector<std::string> executed_order;  // as committed (NewCycle::executed_order); empty: none
  std::optional<std::string> revision;      // as committed (NewCycle::revision)
};

struct CommitOutcome {
  // False when the cycle id already existed (a retry, or another content under the same id): nothing
  // was written and `cycle` is the stored one, whose content_hash tells retry from conflict.
  bool committed = false;
  StoredCycle cycle;
};

struct ServedOrder {
  std::vector<std::string> order;  // first to run first
  std::vector<std::string> changed_files;  // what the prioritize call ranked with (schema 8); empty: none
  std::uint64_t model_version = 0;
  std::int64_t created_at_ms = 0;
};

// What Prioritizer::restore needs.
struct ProjectState {
  std::optional<ModelRecord> model;     // empty until the first cycle commits
  std::vector<TestHistoryRecord> histories; // every test with features, ordered by name
  std::uint64_t cycles_seen = 0;        // the model's, 0 without a model
  std::uint64_t last_seq = 0;           // seq of the newest cycle, 0 without cycles
  // The cycles with changed files after the model's change_evidence_seq, oldest first.
  std::vector<ChangeLogEntry> change_log;
  // Every cycle after the model's checkpoint_seq, oldest first, with its delta; empty without a model.
  std::vector<ModelDeltaEntry> model_log;
};

struct ProjectCounts {
  std::string project;
  std::uint64_t cycles = 0;
  std::uint64_t tests = 0;     // distinct tests ever recorded
  std::uint64_t failures = 0;  // failing results over all cycles
  std::uint64_t model_version = 0;
  std::optional<std::string> last_cycle;  // the newest cycle's client id
};

struct EvaluationMeans {
  std::uint64_t cycles = 0;  // evaluated cycles
  std::optional<double> mean_apfd;   // over cycles with an apfd (cycles with failures)
  std::optional<double> mean_apfdc;
  std::optional<double> mean_nrpa;
  // The shadow baseline's means over the same kind of cycles (those that have a baseline score).
  std::optional<double> mean_baseline_apfd;
  std::optional<double> mean_baseline_apfdc;
  std::optional<double> mean_baseline_nrpa;
};

struct ProjectSummary {
  ProjectCounts counts;
  EvaluationMeans evaluation;
};

struct CycleEvaluation {
  std::string cycle;
  std::uint32_t tests = 0;
  std::uint32_t failures = 0;
  Evaluation evaluation;
};

// One evaluated cycle as the dashboard charts it: scores of both orders and the cycle's test time.
struct CycleSeriesRow {
  std::uint64_t seq = 0;
  std::string cycle;
  std::int64_t created_at_ms = 0;
  std::uint32_t tests = 0;
  std::uint32_t failures = 0;
  Evaluation evaluation;
  std::optional<double> cycle_seconds;  // empty for cycles recorded before schema 6
  std::uint32_t changed_files = 0;      // the cycle's changed files (0 before schema 8)
};

// The changed files of the newest order served for a cycle id no cycle has been posted under yet: the
// change the project's next cycle runs on, as the dashboard's next order reads it.
struct PendingChange {
  std::string cycle;                       // the served cycle id
  std::vector<std::string> changed_files;  // empty: the prioritize call gave none
};

// The detection points of one failing cycle (DetectionPoints), newest cycles first as read.
struct CycleDetection {
  std::string cycle;
  std::uint32_t failures = 0;
  DetectionPoints points;
};

// A project's settings (PUT .../settings). An empty field was never set: the daemon's default holds.
struct ProjectSettings {
  std::optional<std::uint64_t> full_every;  // every Nth cycle selects every test; 0 = never
};

// One failing evaluated cycle as subsets read it: its test time and when its evaluated order (the order
// the cycle was scored with: served, executed or the model's) found each failure (DetectionPoints::qprio:
// ascending shares of cycle_seconds, non-empty).
struct SubsetCycle {
  double cycle_seconds = 0.0;
  std::vector<double> detections;
};

// A project's line on the dashboard's project list.
struct ProjectOverview {
  ProjectCounts counts;
  std::optional<std::int64_t> last_cycle_at_ms;
  std::uint64_t failing_cycles = 0;  // of the window below (at most the window size)
  std::optional<double> mean_apfdc;           // over the newest failing cycles (window)
  std::optional<double> mean_baseline_apfdc;  // same cycles, the shadow baseline
  std::vector<std::optional<double>> apfdc_trend;  // apfdc of those cycles, oldest first
};

struct DatabaseSize {
  std::uint64_t main_bytes = 0;
  std::uint64_t wal_bytes = 0;
  std::uint64_t total() const noexcept { return main_bytes + wal_bytes; }
};

}  // namespace qprio::store
