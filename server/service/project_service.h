// ProjectService: qpriod's project logic with no transport in it — typed, validated requests in, typed
// results out: ingest a cycle (score it, train on it, commit it), rank tests, read what is recorded,
// delete a project. The HTTP layer (server/http/api_routes) maps requests and JSON to and from these
// types (server/service/requests.h). Refusals are ServiceError (server/service/service_error.h: kind,
// field, message); store::StoreError and tcp::DecodeError propagate to the caller, which decides what
// they mean to its client.
// Thread-safe: every method may be called concurrently; cycles of one project are serialised by the
// model cache's per-project write lock and, when other replicas share the store, by the store's
// project lock (Store::lock_project), so each is trained exactly once, in commit order.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/tcp/prioritizer.h"
#include "core/tcp/subset.h"
#include "core/util/name_list.h"
#include "server/cache/model_cache.h"
#include "server/service/requests.h"
#include "server/service/subset_report.h"
#include "server/service/test_views.h"
#include "server/store/records.h"

namespace qprio::store {
class Store;
}

namespace qprio::server {

struct IngestResult {
  bool created = false;  // false: the same cycle had been recorded before (an idempotent retry)
  store::StoredCycle cycle;
  tcp::LearnReport learned;   // empty unless created
  double train_seconds = 0.0; // 0 unless created
};

// One parallel job's share of an order (see tcp::deal_shards).
struct RankShard {
  std::vector<std::string> tests;  // in the order's relative order
  double expected_seconds = 0.0;
};

// What a subset answer rests on (the answer's "subset" object): the one way it was asked, then the figures.
struct SubsetInfo {
  std::optional<double> time_budget, time_share, confidence;
  std::optional<std::size_t> cycles;            // with confidence: the failing cycles it rests on
  std::optional<std::size_t> requested_cycles;  // with confidence: N asked for
  double share = 0.0;                  // selected expected seconds / total_expected_seconds
  double expected_seconds = 0.0;       // of the selected tests
  double total_expected_seconds = 0.0; // of the request's tests (tests recorded only as skipped count 0)
  bool forced_first = false;           // nothing fitted: the first runnable test was taken
  std::optional<std::string> reason;   // set when everything was selected on purpose
};

// The order for a list of tests, as a client receives it.
struct RankResult {
  std::optional<std::string> cycle;
  std::uint64_t model_version = 0;
  util::NameList order;                 // first to run first (truncated to the limit, if any)
  std::optional<std::size_t> selected;  // with a time budget: the prefix of `order` that fits
  std::size_t unknown_tests = 0;        // requested tests without history
  util::NameList new_tests;             // those of them that are in `order`, in their place in it
  // When shards were asked for: `order` (its `selected` prefix with a budget) dealt out to them.
  std::optional<std::vector<RankShard>> shards;
  std::optional<SubsetInfo> subset;  // with time_budget, time_share or confidence
  std::uint64_t full_every = 0;      // the full-run cadence in force (0: none)
  std::optional<std::string> full_run_reason;  // set: a full run, `selected` is the whole order
};

// GET .../subsets: over the project's newest failing evaluated cycles, what a subset of each share of
// the expected time would have caught (SubsetFigures, server/service/subset_report.h).
struct SubsetsReport {
  std::size_t cycles = 0, requested_cycles = 0;
  std::vector<SubsetFigures> shares;
  std::vector<std::pair<double, SubsetFigures>> confidence;  // the target, its figures
  std::optional<std::string> confidence_reason;               // why the targets have no share
};

// One test of the next order with what put it there (from its history before the next cycle).
struct NextOrderEntry {
  std::string test;
  bool new_test = false;                                  // no run recorded yet
  std::optional<std::uint64_t> last_failure_cycles_ago;   // 1: failed in the newest cycle; empty: never failed
  // Its own runs after its last failure (0: its last run failed; empty: never failed), as the tests list
  // counts them (summarize_test): the dashboard words both the same way.
  std::optional<std::uint32_t> runs_since_failure;
  std::uint32_t failures_last_10 = 0;                     // failures among its last 10 runs
  std::uint32_t flaky_runs = 0;                           // cycles whose retries disagreed
  double expected_duration = 0.0;                         // seconds, as the budget and the ranking use it
  // What the pending change (NextOrder::pending_cycle) says of the test (tcp::ChangeSignal).
  bool own_file_changed = false;
  struct CoFailure {
    std::string key;            // the changed file or directory the evidence was learned under
    std::uint32_t failures = 0;  // the test failed this many of the ...
    std::uint32_t changes = 0;   // ... times the key changed
  };
  std::optional<CoFailure> co_failure;  // only when the evidence has a co-failure rate above 0
};

struct NextOrder {
  std::uint64_t model_version = 0;
  std::size_t tests = 0;  // tests ranked (the project's recent tests), before the limit
  // The newest served cycle not posted yet, whose changed files the order is ranked with; empty: none.
  std::optional<std::string> pending_cycle;
  std::size_t changed_files = 0;
  std::vector<NextOrderEntry> order;
};

// The learned model as the dashboard shows it.
struct ModelInfo {
  std::uint64_t version = 0;
  std::uint64_t cycles_seen = 0;
  std::uint64_t failing_cycles = 0;
  std::uint64_t pairs_trained = 0;
  std::size_t known_tests = 0;
  tcp::AgentConfig config;
};

// The dashboard's detection curve over the newest failing cycles: at each share x of a cycle's test time,
// the share of its failures found by then, averaged over the cycles (each cycle weighs the same).
struct DetectionCurve {
  std::size_t cycles = 0;    // failing cycles used
  std::uint64_t failures = 0;
  std::vector<double> x;     // 0, 1/steps, ..., 1
  std::vector<double> qprio, baseline, optimal;
};

class ProjectService {
 public:
  // GET prioritize ranks the tests seen in this many newest cycles: tests removed from a suite drop
  // out after a while, tests skipped now and then stay in.
  static constexpr std::uint64_t kRecentCycles = 10;

  // `store` and `cache` must outlive the service.
  ProjectService(store::Store& store, ModelCache& cache);

  // Records one cycle: scores the order it ran in (the served order for its id, else the model's),
  // trains on it and commits cycle, results, histories, model and evaluation in one transaction, with
  // its content hash (server/service/cycle_identity.h). The cycle's changed files are the request's,
  // else those the served order was ranked with. An id recorded with the same content answers the
  // stored cycle (created false); with different content it throws ServiceError cycle_conflict.
  IngestResult ingest_cycle(const std::string& project, const CycleRequest& request);
  // The same, moving the request's names into the merged results instead of copying them.
  IngestResult ingest_cycle(const std::string& project, CycleRequest&& request);

  // POST prioritize: the order for the given tests, ranked with the request's changed files; remembers
  // it (with those files) as served when a cycle id is given.
  // An unknown project gets the cold-start order (and is created by a served order).
  RankResult rank(const std::string& project, const PrioritizeRequest& request);
  // GET prioritize: the order for the project's recent tests. Throws ServiceError project_not_found.
  RankResult rank_recent(const std::string& project, const PrioritizeQuery& query);
  // A subset (time_budget, time_share, confidence) is filled knapsack-style in priority order
  // (tcp::fill_time_budget; never empty; tests recorded only as skipped never bought) and put first in
  // the order. A confidence target reads the project's newest failing evaluated cycles; with fewer than
  // tcp::kMinConfidenceCycles everything is selected. Every full_every-th cycle (the request's, else the
  // project's setting, else set_default_full_every's) and a request with `full` select everything.

  // ---- settings and subsets (project_service_subsets.cpp) ----
  // GET settings: the stored settings (full_every 0 when never set); throws ServiceError project_not_found.
  store::ProjectSettings settings(const std::string& project);
  // PUT settings: stores them (creating the project) and answers them as settings() would.
  store::ProjectSettings save_settings(const std::string& project, const SettingsRequest& request);
  // GET subsets. Throws ServiceError project_not_found.
  SubsetsReport subsets(const std::string& project, const SubsetsQuery& query);
  // The full_every of projects without a setting (qpriod --full-every); set once before serving.
  void set_default_full_every(std::uint64_t n) noexcept { default_full_every_ = n; }

  // Throws ServiceError project_not_found or cycle_not_found (invalid_request for a bad id).
  store::CycleResults cycle(const std::string& project, const std::string& client_id);
  std::vector<store::ProjectCounts> projects();
  store::ProjectSummary summary(const std::string& project);
  std::vector<store::CycleEvaluation> evaluations(const std::string& project, std::size_t limit);
  // Throws ServiceError project_not_found.
  void delete_project(const std::string& project);

  // ---- dashboard reads (project_service_dashboard.cpp); each throws ServiceError project_not_found ----
  // The top `limit` of GET prioritize's order (same model, same tests) with each test's reasons, ranked
  // with the changed files of the newest served cycle not posted yet (Store::pending_change), if any.
  NextOrder next_order(const std::string& project, std::size_t limit);
  ModelInfo model_info(const std::string& project);
  std::vector<store::CycleSeriesRow> series(const std::string& project, std::size_t limit);
  DetectionCurve detection_curve(const std::string& project, std::size_t cycles, std::size_t steps);
  std::vector<store::ProjectOverview> overview(std::size_t failing_window);
  // GET tests: the project's tests with their recorded figures (project_service_test_views.cpp).
  // GET tests/{test}: one test with its newest results. Throw ServiceError project_not_found,
  // test_not_found, or invalid_request for an invalid test name.
  TestList tests(const std::string& project, const TestsQuery& query);
  TestDetail test(const std::string& project, const std::string& test);
  // GET flaky: the flaky tests of the newest `window` cycles. Throws ServiceError project_not_found.
  std::vector<FlakyTest> flaky(const std::string& project, std::size_t window);

  // The database answers (for /readyz); logs why not.
  bool ready();
  // Database file + WAL bytes (for /metrics); empty, with a warning logged, when unreadable.
  std::optional<std::uint64_t> database_bytes();
  ModelCacheStats cache_stats() const;

  // Called (on the request's thread, after the commit) with the project of every newly committed
  // cycle; set once before serving. Retention uses it to prune without polling.
  void set_commit_listener(std::function<void(const std::string& project)> listener) {
    commit_listener_ = std::move(listener);
  }
  // Called (on the request's thread, after the delete) with every deleted project; set once before serving.
  void set_delete_listener(std::function<void(const std::string& project)> listener) {
    delete_listener_ = std::move(listener);
  }

 private:
  // The committed model for reading: the cached one, checked against the stored version when other
  // replicas may commit (store shared()); nullptr for an unknown project.
  ProjectModelPtr committed_model(std::string_view project);
  // committed_model, or an untrained one for an unknown project.
  ProjectModelPtr model_or_cold(std::string_view project);
  // The committed model under the project's write lock (and the store's project lock), reloaded when
  // another replica committed a newer version.
  ProjectModelPtr current_model(ModelCache::WriteLock& lock, std::string_view project);
  // ingest_cycle once the changed files are canonical, the content hashed and the results merged
  // (`request`'s results are not read).
  IngestResult ingest_merged(const std::string& project, const CycleRequest& request, const std::string& content_hash,
                             const std::vector<tcp::MergedResult>& merged);
  // Commits `cycle` (learned on a copy of `base`, published as `next` once committed) and answers it.
  IngestResult commit_learned(ModelCache::WriteLock& lock, const CycleRequest& request, store::NewCycle& cycle,
                              const std::vector<tcp::MergedResult>& merged, ProjectModelPtr next);
  // What a prioritize call asked for beyond its tests.
  struct RankAsk {
    std::optional<std::string> cycle;
    std::optional<double> time_budget;
    SubsetFields subset;
    std::optional<std::size_t> limit;
    std::optional<std::size_t> shards;
  };
  // How the answer selects, decided from the ask, the project's settings and its failing cycles.
  struct SubsetPlan {
    std::uint64_t full_every = 0;
    std::optional<std::string> full_run_reason;
    std::optional<SubsetInfo> info;        // empty: no subset asked
    std::optional<double> budget_seconds;  // else a share of the total (info->share holds it)
    bool everything = false;               // selected on purpose (info->reason says why)
    // What the order is for: a subset cut from its front (a budget, a share below 1, a confidence share)
    // or the whole order (no subset asked, a full run, too few cycles for the target).
    tcp::RankObjective objective() const noexcept {
      if (!info || everything || full_run_reason) return tcp::RankObjective::all_failures;
      return budget_seconds ? tcp::RankObjective::first_failure : tcp::objective_of_share(info->share);
    }
  };
  SubsetPlan plan_subset(const std::string& project, const ProjectModel& model, const RankAsk& ask) const;
  RankResult rank_and_serve(const std::string& project, const util::NameList& tests, const RankAsk& ask,
                            const tcp::ChangeSet& changes, std::span<const std::string> changed_files);
  // The answer's lists are NameLists too: a 100,000-name order is two buffers, not 100,000 strings.
  RankResult rank_with(const std::string& project, const ProjectModel& model, const util::NameList& tests,
                       const RankAsk& ask, const tcp::ChangeSet& changes) const;
  // Puts the plan's selection first in `ranking` (positions into the request's tests) and fills
  // result.selected / subset / full_run_reason.
  void select(const ProjectModel& model, const SubsetPlan& plan, const std::vector<const tcp::TestHistory*>& found,
              std::vector<std::size_t>& ranking, RankResult& result) const;

  store::Store& store_;
  ModelCache& cache_;
  std::function<void(const std::string&)> commit_listener_;
  std::function<void(const std::string&)> delete_listener_;
  std::uint64_t default_full_every_ = 0;
};

}  // namespace qprio::server
