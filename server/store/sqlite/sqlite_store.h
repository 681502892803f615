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

  bool shared() const noexcept override { return false; }
  ProjectLock lock_project(std::string_view) override { return {}; }
  std::optional<std::uint64_t> model_version(std::string_view project) const override;

  // ---- writes (serialised on the writer connection; sqlite_commit.cpp, sqlite_write.cpp) ----

  CommitOutcome commit_cycle(const NewCycle& cycle) override;
  void save_served_order(std::string_view project, std::string_view client_id, std::span<const std::string> order,
                         std::uint64_t model_version, std::span<const std::string> changed_files) override;
  bool delete_project(std::string_view project) override;

  // ---- reads (reader pool; each a consistent snapshot; sqlite_read.cpp) ----

  bool project_exists(std::string_view project) const override;
  std::optional<CycleResults> cycle_results(std::string_view project, std::string_view client_id) const override;
  std::optional<ServedOrder> find_served_order(std::string_view project, std::string_view client_id) const override;
  std::optional<PendingChange> pending_change(std::string_view project) const override;
  std::optional<ProjectState> load_project_state(std::string_view project) const override;
  std::vector<std::string> recent_tests(std::string_view project, std::uint64_t n_cycles) const override;
  std::vector<ProjectCounts> list_projects() const override;
  std::optional<ProjectSummary> project_summary(std::string_view project) const override;
  std::optional<std::vector<CycleEvaluation>> evaluations(std::string_view project, std::size_t limit) const override;

  // ---- dashboard reads (sqlite_dashboard.cpp) ----

  std::optional<std::vector<CycleSeriesRow>> cycle_series(std::string_view project, std::size_t limit) const override;
  std::optional<std::vector<CycleDetection>> detections(std::string_view project, std::size_t limit) const override;
  std::vector<ProjectOverview> overview(std::size_t failing_window) const override;

  // ---- subsets and settings (sqlite_settings.cpp) ----

  std::optional<std::vector<SubsetCycle>> subset_cycles(std::string_view project, std::size_t limit) const override;
  std::optional<ProjectSettings> project_settings(std::string_view project) const override;
  void save_project_settings(std::string_view project, const ProjectSettings& settings) override;

  // ---- per-test views (sqlite_test_views.cpp) ----

  std::vector<std::optional<std::string>> cycle_ids(std::string_view project, std::span<const std::uint64_t> seqs) const override;
  std::optional<TestResults> test_results(std::string_view project, std::string_view test, std::size_t limit) const override;
  std::optional<std::vector<FlakyTestRow>> flaky_tests(std::string_view project, std::uint64_t window) const override;

  // Throws StoreError when the database does not answer a query, when the file at its path is no longer
  // the one the store opened (removed or replaced under the daemon: commits would go to an unlinked
  // inode), when its file system has become read-only, or when the latest WAL checkpoint failed (for /readyz).
  void ping() const override;
  // Sizes of the database file and its WAL on disk (for /metrics); a missing WAL counts 0.
  // Throws StoreError (io) when a size cannot be read: the file is gone, or stat fails.
  DatabaseSize database_size() const override;

  // ---- maintenance (sqlite_retention.cpp, sqlite_repair.cpp) ----

  std::vector<std::string> project_names() const override;
  PruneStep prune_results(std::string_view project, std::uint64_t retain_cycles, std::uint64_t after_seq,
                          std::size_t max_rows, std::size_t max_cycles) override;
  std::optional<RetainedHistory> for_each_retained_cycle(std::string_view project,
                                                         const std::function<void(const CycleResults&)>& each) const override;
  bool replace_model_and_histories(std::string_view project, std::uint64_t expected_version, const ModelRecord& model,
                                   const std::vector<TestHistoryRecord>& histories) override;

  // The writer mutex and one write transaction are held by the import until it ends (sqlite_copy.cpp).
  void export_rows(RowSink& sink) const override;
  std::unique_ptr<RowImport> import_rows() override;

 private:
  std::filesystem::path path_;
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
