// SqliteStore: the Store over one SQLite file, written by this process alone (the default --db).
// Thread-safe: every method may be called from any thread. Writes go through one writer connection
// under an internal mutex (so they are serialised globally); reads use a pool of reader connections
// and never wait for a write in progress (WAL). Not shared(): lock_project is a no-op, and the
// daemon's in-process write lock is the only serialisation a project's writes need.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "server/store/sqlite/connection.h"
#include "server/store/maintenance.h"
#include "server/store/sqlite/reader_pool.h"
#include "server/store/records.h"
#include "server/store/store.h"
#include "server/store/store_error.h"
#include "server/store/test_id_cache.h"
#include "server/store/test_records.h"
#include "server/store/sqlite/wal_checkpointer.h"

namespace qprio::store {

// Device and inode of a file: what stays the same while it is the same file.
struct FileIdentity {
  std::uint64_t device = 0;
  std::uint64_t inode = 0;
  bool operator==(const FileIdentity&) const = default;
};

class SqliteStore final : public Store {
 public:
  // Opens or creates the database at `path` and migrates it to the newest schema.
  // Throws StoreError: not_a_database, schema_too_new, cannot_open, corrupt, io ...
  explicit SqliteStore(const std::filesystem::path& path, StoreOptions options = {});

  const std::filesystem::path& path() const noexcept { return path_; }
  std::string_view backend() const noexcept override { return "sqlite"; }
  int schema_version() const noexcept override { return schema_version_; }
  bool shared() const noexcept override { return false; }
  ProjectLock lock_project(std::string_view) override { return {}; }
  std::optional<std::uint64_t> model_version(std::string_view project) const override;

  // ---- writes (serialised on the writer connection) ----

  // The project's id, creating the project if needed.
  std::int64_t ensure_project(std::string_view project) override;

  // One cycle in one transaction: the project (created on first use), the cycle, its results, the
  // feature upserts, the new model and the evaluation. All or nothing; durable when it returns.
  // If the cycle id already exists nothing is written and the stored cycle is returned.
  // Throws StoreError (constraint for invalid rows, conflict for a stale base_model_version).
  CommitOutcome commit_cycle(const NewCycle& cycle) override;

  // Records the order prioritize served for a cycle id (creating the project; a later call for the
  // same id replaces the earlier order, the newest one being what the CI job ran).
  void save_served_order(std::string_view project, std::string_view cycle_id, std::span<const std::string> order,
                         std::uint64_t model_version, std::span<const std::string> changed_files) override;
  using Store::save_served_order;

  // Removes the project and everything recorded for it. False when there was no such project.
  bool delete_project(std::string_view project) override;

  // ---- reads (reader pool; each a consistent snapshot) ----

  bool project_exists(std::string_view project) const override;
  std::optional<StoredCycle> find_cycle(std::string_view project, std::string_view cycle_id) const override;
  // The cycle and its results in one snapshot; empty when the project or the cycle is unknown
  // (tell the two apart with project_exists).
  std::optional<CycleResults> cycle_results(std::string_view project, std::string_view cycle_id) const override;
  std::optional<ServedOrder> find_served_order(std::string_view project, std::string_view cycle_id) const override;
  std::optional<PendingChange> pending_change(std::string_view project) const override;
  // Empty for an unknown project.
  std::optional<ProjectState> load_project_state(std::string_view project) const override;
  // Distinct tests with a result in the newest `n_cycles` cycles, ordered by name.
  std::vector<std::string> recent_tests(std::string_view project, std::uint64_t n_cycles) const override;
  // Ordered by project name.
  std::vector<ProjectCounts> list_projects() const override;
  std::optional<ProjectSummary> project_summary(std::string_view project) const override;
  // The newest `limit` evaluated cycles, oldest first; empty optional for an unknown project.
  std::optional<std::vector<CycleEvaluation>> evaluations(std::string_view project, std::size_t limit) const override;

  // ---- dashboard reads (store_dashboard.cpp) ----

  // The newest `limit` evaluated cycles with their test time, oldest first; empty optional for an
  // unknown project.
  std::optional<std::vector<CycleSeriesRow>> cycle_series(std::string_view project, std::size_t limit) const override;
  // The detection points of the newest `limit` failing cycles that have them, newest first; empty
  // optional for an unknown project.
  std::optional<std::vector<CycleDetection>> detections(std::string_view project, std::size_t limit) const override;
  // Every project with its counts, when its newest cycle arrived and qprio's and the baseline's APFDc
  // over its newest `failing_window` failing cycles; ordered by name.
  std::vector<ProjectOverview> overview(std::size_t failing_window) const override;
  // ---- subsets and settings (store_settings.cpp) ----
  std::optional<std::vector<SubsetCycle>> subset_cycles(std::string_view project, std::size_t limit) const override;
  std::optional<ProjectSettings> project_settings(std::string_view project) const override;
  void save_project_settings(std::string_view project, const ProjectSettings& settings) override;
  // ---- per-test views (store_tests.cpp) ----

  // Every test of the project with its stored history, ordered by name; empty optional for an unknown
  // project.
  // The client ids of the project's cycles with these sequence numbers (same length and order as
  // `seqs`; empty where no such cycle is stored).
  std::vector<std::optional<std::string>> cycle_ids(std::string_view project, std::span<const std::uint64_t> seqs) const override;
  // One test with its newest `limit` results, oldest first; empty when the project or the test is
  // unknown (tell the two apart with project_exists).
  std::optional<TestResults> test_results(std::string_view project, std::string_view test, std::size_t limit) const override;
  // The tests with flaky evidence in the newest `window` cycles, by name; empty optional for an
  // unknown project.
  std::optional<std::vector<FlakyTestRow>> flaky_tests(std::string_view project, std::uint64_t window) const override;

  // Throws StoreError when the database does not answer a query, when the file at path() is no longer
  // the one the store opened (removed or replaced under the daemon: commits would go to an unlinked
  // inode), when its file system has become read-only, or when the latest WAL checkpoint failed (for /readyz).
  void ping() const override;
  // Sizes of the database file and its WAL on disk (for /metrics); a missing WAL counts 0.
  // Throws StoreError (io) when a size cannot be read: the file is gone, or stat fails.
  DatabaseSize database_size() const override;

  // ---- maintenance (server/store/sqlite/sqlite_retention.cpp, repair.cpp) ----

  // Every project's name, ordered by name.
  std::vector<std::string> project_names() const override;
  // One small retention transaction: deletes the raw results of `project`'s cycles older than its
  // newest `retain_cycles` (> 0), oldest first, from the cycle after `after_seq`, stopping after the
  // cycle that reaches `max_rows` rows or after `max_cycles` cycles. Cycle rows, evaluations,
  // histories and the model are kept.
  PruneStep prune_results(std::string_view project, std::uint64_t retain_cycles, std::uint64_t after_seq,
                          std::size_t max_rows, std::size_t max_cycles) override;
  // Calls `each` with every cycle of `project` that still has results, oldest first, each with its
  // results ordered by test name, all from one snapshot. Empty optional for an unknown project.
  std::optional<RetainedHistory> for_each_retained_cycle(std::string_view project,
                                                         const std::function<void(const CycleResults&)>& each) const override;
  // Replaces the project's model and every test history with rebuilt ones in one transaction (the
  // repair of an undecodable blob), unless the stored model version is no longer `expected_version`
  // (0: no model): then nothing is written and the answer is false. Histories carry last_seen_seq.
  bool replace_model_and_histories(std::string_view project, std::uint64_t expected_version, const ModelRecord& model,
                                   const std::vector<TestHistoryRecord>& histories) override;

  // SQLite: the writer mutex and one write transaction are held by the import until it ends.
  void export_rows(RowSink& sink) const override;
  std::unique_ptr<RowImport> import_rows() override;

 private:
  std::filesystem::path path_;
  StoreOptions options_;
  int schema_version_ = 0;
  mutable std::mutex writer_mutex_;
  Connection writer_;
  FileIdentity opened_file_;  // of path_ right after the writer opened it
  mutable ReaderPool readers_;
  // Checkpoints the writer's WAL off the commit path; its health is part of ping().
  WalCheckpointer checkpointer_;
  // Under writer_mutex_: ids committed through writer_. data_version_ is the writer's PRAGMA
  // data_version after its last write transaction: another value means another connection (another
  // process) wrote the file since, and the cache is cleared before it is trusted again.
  TestIdCache test_ids_;
  std::int64_t data_version_ = -1;
  // Clears test_ids_ when another connection wrote the database. Caller holds writer_mutex_.
  void check_test_id_cache();
};

}  // namespace qprio::store
