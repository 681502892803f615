// PostgresStore: the Store over a PostgreSQL database that any number of qpriod replicas share.
// Thread-safe: every method may be called from any thread; each borrows a pooled connection for its
// one transaction (PgPool reconnects after the server was lost: calls fail with
// StoreErrorKind::unavailable while it is down and work again when it is back). Writes of one project
// are serialised in the database, not in the process: commit_cycle locks the project's row
// (SELECT ... FOR NO KEY UPDATE) before its duplicate and version checks, so concurrent commits through
// different replicas apply one after the other and a model trained from a stale version is refused
// (stale_version). lock_project takes a session advisory lock on a connection of its own pool, so
// replicas take turns at learn-then-commit instead of refusing each other.
#pragma once

#include <functional>
#include <string>

#include "server/store/postgres/pg_pool.h"
#include "server/store/store.h"
#include "server/store/test_id_cache.h"

namespace qprio::store {

class PostgresStore final : public Store {
 public:
  // Connects to the database named by `uri` (a libpq URI or key=value string; the password may come
  // from PGPASSWORD or ~/.pgpass as libpq reads them) and migrates it to the newest schema under the
  // migration lock. Throws StoreError: unavailable, cannot_open, not_a_database, schema_too_new ...
  explicit PostgresStore(const std::string& uri, StoreOptions options = {});

  bool shared() const noexcept override { return true; }

  // ---- writes (postgres_commit.cpp, postgres_store.cpp) ----
  CommitOutcome commit_cycle(const NewCycle& cycle) override;
  void save_served_order(std::string_view project, std::string_view client_id, std::span<const std::string> order,
                         std::uint64_t model_version, std::span<const std::string> changed_files) override;
  bool delete_project(std::string_view project) override;
  ProjectLock lock_project(std::string_view project) override;

  // ---- reads (postgres_read.cpp) ----
  bool project_exists(std::string_view project) const override;
  std::optional<std::uint64_t> model_version(std::string_view project) const override;
  std::optional<CycleResults> cycle_results(std::string_view project, std::string_view client_id) const override;
  std::optional<ServedOrder> find_served_order(std::string_view project, std::string_view client_id) const override;
  std::optional<PendingChange> pending_change(std::string_view project) const override;
  std::optional<ProjectState> load_project_state(std::string_view project) const override;
  std::vector<std::string> recent_tests(std::string_view project, std::uint64_t n_cycles) const override;
  std::vector<ProjectCounts> list_projects() const override;
  std::optional<ProjectSummary> project_summary(std::string_view project) const override;
  std::optional<std::vector<CycleEvaluation>> evaluations(std::string_view project, std::size_t limit) const override;

  // ---- dashboard reads (postgres_dashboard.cpp) ----
  std::optional<std::vector<CycleSeriesRow>> cycle_series(std::string_view project, std::size_t limit) const override;
  std::optional<std::vector<CycleDetection>> detections(std::string_view project, std::size_t limit) const override;
  std::vector<ProjectOverview> overview(std::size_t failing_window) const override;

  // ---- subsets and settings (postgres_settings.cpp) ----
  std::optional<std::vector<SubsetCycle>> subset_cycles(std::string_view project, std::size_t limit) const override;
  std::optional<ProjectSettings> project_settings(std::string_view project) const override;
  void save_project_settings(std::string_view project, const ProjectSettings& settings) override;

  // ---- per-test views (postgres_test_views.cpp) ----
  std::vector<std::optional<std::string>> cycle_ids(std::string_view project,
                                                    std::span<const std::uint64_t> seqs) const override;
  std::optional<TestResults> test_results(std::string_view project, std::string_view test,
                                          std::size_t limit) const override;
  std::optional<std::vector<FlakyTestRow>> flaky_tests(std::string_view project, std::uint64_t window) const override;

  void ping() const override;
  // pg_database_size of the database (main_bytes; the server's WAL is shared by all its databases).
  DatabaseSize database_size() const override;

  // ---- maintenance (postgres_maintenance.cpp) ----
  std::vector<std::string> project_names() const override;
  PruneStep prune_results(std::string_view project, std::uint64_t retain_cycles, std::uint64_t after_seq,
                          std::size_t max_rows, std::size_t max_cycles) override;
  std::optional<RetainedHistory> for_each_retained_cycle(
      std::string_view project, const std::function<void(const CycleResults&)>& each) const override;
  bool replace_model_and_histories(std::string_view project, std::uint64_t expected_version, const ModelRecord& model,
                                   const std::vector<TestHistoryRecord>& histories) override;

  // ---- copying (postgres_copy.cpp): the rows travel in multi-row INSERTs of one transaction; the id
  // sequences are moved past the copied ids at commit ----
  void export_rows(RowSink& sink) const override;
  std::unique_ptr<RowImport> import_rows() override;

 private:
  mutable pg::PgPool queries_;
  mutable pg::PgPool locks_;
  // Ids of tests this process saw committed (TestIdCache: safe across replicas, since a project's test
  // rows only go with the project, and a project created again has another identity id).
  TestIdCache test_ids_;
};

}  // namespace qprio::store
