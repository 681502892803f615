// Store: qpriod's database behind typed functions, the one interface the rest of the server sees;
// SqliteStore (a file, one process) and PostgresStore (a server, any number of qpriod replicas)
// implement it with the same semantics, and open_store picks one by the --db string.
// Thread-safe: every method may be called from any thread. The store does not serialise a caller's
// read-then-write sequence: the daemon serialises learn -> commit_cycle per project (in its process
// with the model cache's write lock, across replicas with lock_project). commit_cycle alone decides,
// inside its transaction, whether the cycle id is new, and (when the cycle names it) checks the model
// version it was trained from, so a race can never write a cycle twice or commit a model trained from a
// stale one.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "server/store/sqlite/connection.h"
#include "server/store/maintenance.h"
#include "server/store/records.h"
#include "server/store/store_error.h"
#include "server/store/table_rows.h"
#include "server/store/test_records.h"

namespace qprio::store {

struct StoreOptions {
  // SQLite: reader connections. PostgreSQL: connections for queries (each call borrows one).
  std::size_t readers = 4;
  // SQLite: how long a locked database is retried. PostgreSQL: how long a call waits for a free
  // pooled connection before failing with StoreErrorKind::busy.
  std::chrono::milliseconds busy_timeout{5000};
  // SQLite FULL: a commit that returned has been fsynced, so a 2xx is durable even across power loss
  // (see Synchronous). Benchmarks may lower it to measure the cost; qpriod never does. PostgreSQL
  // keeps the server's synchronous_commit (on by default: a returned commit is flushed).
  Synchronous synchronous = Synchronous::full;
  // PostgreSQL: connections that hold a project's cross-replica lock (see Store::lock_project),
  // opened on first use. Kept apart from the query connections: a lock holder borrows a query
  // connection to commit, and could otherwise wait for one that another lock holder keeps.
  std::size_t lock_connections = 16;
  // Both: heap bytes for the committed test ids by name (TestIdCache), so a commit of known tests looks
  // none up. About 45 bytes per test of 30-byte names: the default holds some 700,000 tests; beyond
  // it the least recently committed projects are looked up again. 0: no cache.
  std::size_t test_id_cache_bytes = std::size_t{32} << 20;
};

// A held cross-replica lock on one project's writes (see Store::lock_project); released when it is
// destroyed. Empty (nothing held) for a store that only one process writes.
class ProjectLock {
 public:
  class Held {
   public:
    virtual ~Held() = default;
  };
  ProjectLock() = default;
  explicit ProjectLock(std::unique_ptr<Held> held) noexcept : held_(std::move(held)) {}

 private:
  std::unique_ptr<Held> held_;
};

class Store {
 public:
  virtual ~Store() = default;
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  // True when other processes may commit to the same database (PostgreSQL): a cached model must then
  // be checked against model_version before it is served, and writers take lock_project.
  virtual bool shared() const noexcept = 0;

  // ---- writes ----

  // One cycle in one transaction: the project (created on first use), the cycle, its results, the
  // feature upserts, the new model and the evaluation. All or nothing; durable when it returns.
  // If the cycle id already exists nothing is written and the stored cycle is returned (committed false).
  // Throws StoreError: invalid_argument for a cycle that cannot be written (nothing started),
  // constraint for invalid rows, stale_version for a base_model_version that is no longer committed.
  virtual CommitOutcome commit_cycle(const NewCycle& cycle) = 0;

  // Records the order prioritize served for a cycle id with the changed files it was ranked with
  // (creating the project; a later call for the same id replaces the earlier order and files, the
  // newest one being what the CI job ran).
  virtual void save_served_order(std::string_view project, std::string_view client_id,
                                 std::span<const std::string> order, std::uint64_t model_version,
                                 std::span<const std::string> changed_files) = 0;

  // Removes the project and everything recorded for it. False when there was no such project.
  virtual bool delete_project(std::string_view project) = 0;

  // Waits until no other process holds the project's write lock and takes it, for as long as the
  // returned guard lives: with it, learn-then-commit of one project runs in one process at a time, so
  // replicas train each cycle once, in commit order, instead of refusing each other's stale models.
  // A no-op for a store only this process writes. The lock is an optimisation of the happy path:
  // commit_cycle's version check stays the guarantee (a lock lost with its connection cannot corrupt).
  virtual ProjectLock lock_project(std::string_view project) = 0;

  // ---- reads (each a consistent snapshot) ----

  virtual bool project_exists(std::string_view project) const = 0;
  // The version of the project's committed model (0 before the first cycle); empty for an unknown
  // project. One indexed lookup: what a replica checks its cached model against.
  virtual std::optional<std::uint64_t> model_version(std::string_view project) const = 0;
  // The cycle and its results in one snapshot; empty when the project or the cycle is unknown
  // (tell the two apart with project_exists).
  virtual std::optional<CycleResults> cycle_results(std::string_view project, std::string_view client_id) const = 0;
  virtual std::optional<ServedOrder> find_served_order(std::string_view project, std::string_view client_id) const = 0;
  // The newest served order (by time served) whose cycle id has no committed cycle yet, with the changed
  // files it was ranked with; empty when there is none (or the project is unknown).
  virtual std::optional<PendingChange> pending_change(std::string_view project) const = 0;
  // Empty for an unknown project.
  virtual std::optional<ProjectState> load_project_state(std::string_view project) const = 0;
  // Distinct tests with a result in the newest `n_cycles` cycles, ordered by name.
  virtual std::vector<std::string> recent_tests(std::string_view project, std::uint64_t n_cycles) const = 0;
  // Ordered by project name.
  virtual std::vector<ProjectCounts> list_projects() const = 0;
  virtual std::optional<ProjectSummary> project_summary(std::string_view project) const = 0;
  // The newest `limit` evaluated cycles, oldest first; empty optional for an unknown project.
  virtual std::optional<std::vector<CycleEvaluation>> evaluations(std::string_view project,
                                                                  std::size_t limit) const = 0;

  // ---- dashboard reads ----

  // The newest `limit` evaluated cycles with their test time, oldest first; empty optional for an
  // unknown project.
  virtual std::optional<std::vector<CycleSeriesRow>> cycle_series(std::string_view project,
                                                                  std::size_t limit) const = 0;
  // The detection points of the newest `limit` failing cycles that have them, newest first; empty
  // optional for an unknown project.
  virtual std::optional<std::vector<CycleDetection>> detections(std::string_view project,
                                                                std::size_t limit) const = 0;
  // Every project with its counts, when its newest cycle arrived and qprio's and the baseline's APFDc
  // over its newest `failing_window` failing cycles; ordered by name.
  virtual std::vector<ProjectOverview> overview(std::size_t failing_window) const = 0;

  // The detection points of the project's newest `limit` failing evaluated cycles that ran everything
  // (those with at least one failure found by their evaluated order and DetectionPoints::ran_everything:
  // a subset cycle's shares are censored at its subset), newest first; what a confidence target and
  // GET .../subsets rest on. Reads only failing cycles (an index of them), skipping the incomplete ones.
  // Empty optional for an unknown project.
  virtual std::optional<std::vector<SubsetCycle>> subset_cycles(std::string_view project,
                                                                std::size_t limit) const = 0;

  // ---- project settings ----

  // The project's settings (fields never set are empty); empty optional for an unknown project.
  virtual std::optional<ProjectSettings> project_settings(std::string_view project) const = 0;
  // Stores the set fields of `settings` (creating the project); fields left empty keep their stored value.
  virtual void save_project_settings(std::string_view project, const ProjectSettings& settings) = 0;

  // ---- per-test views ----

  // The client ids of the project's cycles with these sequence numbers (same length and order as
  // `seqs`; empty where no such cycle is stored).
  virtual std::vector<std::optional<std::string>> cycle_ids(std::string_view project,
                                                            std::span<const std::uint64_t> seqs) const = 0;
  // One test with its newest `limit` results, oldest first; empty when the project or the test is
  // unknown (tell the two apart with project_exists).
  virtual std::optional<TestResults> test_results(std::string_view project, std::string_view test,
                                                  std::size_t limit) const = 0;
  // The tests with flaky evidence in the newest `window` cycles, by name; empty optional for an
  // unknown project.
  virtual std::optional<std::vector<FlakyTestRow>> flaky_tests(std::string_view project,
                                                               std::uint64_t window) const = 0;

  // Throws StoreError when the database does not answer a query (for /readyz); PostgreSQL: also
  // reconnects a pooled connection that was lost, so readiness returns with the server.
  virtual void ping() const = 0;
  // The database's size on disk (for /metrics). Throws StoreError when it cannot be read.
  virtual DatabaseSize database_size() const = 0;

  // ---- maintenance ----

  // Every project's name, ordered by name.
  virtual std::vector<std::string> project_names() const = 0;
  // One small retention transaction: deletes the raw results of `project`'s cycles older than its
  // newest `retain_cycles` (> 0), oldest first, from the cycle after `after_seq`, stopping after the
  // cycle that reaches `max_rows` rows or after `max_cycles` cycles. Cycle rows, evaluations,
  // histories and the model are kept.
  virtual PruneStep prune_results(std::string_view project, std::uint64_t retain_cycles, std::uint64_t after_seq,
                                  std::size_t max_rows, std::size_t max_cycles) = 0;
  // Calls `each` with every cycle of `project` that still has results, oldest first, each with its
  // results ordered by test name, all from one snapshot. Empty optional for an unknown project.
  virtual std::optional<RetainedHistory> for_each_retained_cycle(
      std::string_view project, const std::function<void(const CycleResults&)>& each) const = 0;
  // Replaces the project's model and every test history with rebuilt ones in one transaction (the
  // repair of an undecodable blob), unless the stored model version is no longer `expected_version`
  // (0: no model): then nothing is written and the answer is false. Histories carry last_seen_seq.
  // The model's blob becomes the checkpoint as of the newest cycle (the deltas it supersedes cleared),
  // so the next load's model_log is empty.
  virtual bool replace_model_and_histories(std::string_view project, std::uint64_t expected_version,
                                           const ModelRecord& model,
                                           const std::vector<TestHistoryRecord>& histories) = 0;

  // ---- copying a whole database (qpriod copy, server/store/copy.h) ----

  // Hands every row of every table to `sink`, tables in copied_tables() order, all from one snapshot.
  virtual void export_rows(RowSink& sink) const = 0;
  // An import of rows into this database in one transaction (rows keep their ids). Throws StoreError
  // (invalid_argument) when the database already holds a project: a copy never merges two histories.
  // While it lives, this store's other writes wait (SQLite) or run beside it (PostgreSQL).
  virtual std::unique_ptr<RowImport> import_rows() = 0;

 protected:
  Store() = default;
};

// True for a libpq connection URI (postgresql:// or postgres://); anything else is a SQLite path.
bool is_postgres_uri(std::string_view db) noexcept;

// Opens (and migrates) the database named by `db`: a libpq URI opens a PostgresStore, anything else
// the SQLite file at that path. Throws StoreError as the chosen backend's constructor does.
std::unique_ptr<Store> open_store(const std::string& db, StoreOptions options = {});

// `db` with any password of a URI replaced by "***", for logs and error messages.
std::string redacted_db(std::string_view db);

}  // namespace qprio::store
