#include "server/service/project_service.h"

#include <algorithm>
#include <chrono>
#include <optional>
#include <vector>

#include "core/tcp/collection_errors.h"
#include "core/tcp/shards.h"
#include "server/runtime/logging.h"
#include "server/service/cycle_conflict.h"
#include "server/service/cycle_evaluation.h"
#include "server/service/cycle_identity.h"
#include "server/service/model_mapping.h"
#include "server/service/service_error.h"
#include "server/service/validation.h"
#include "server/store/store.h"

namespace qprio::server {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

ServiceError cycle_conflict(const std::string& client_id, const std::string& difference) {
  return ServiceError(ServiceErrorKind::cycle_conflict, "cycle",
                      "cycle '" + client_id + "' was already recorded with different results: " + difference);
}

// The cycle to learn and store: `merged`, plus the known tests that take over a collection error's
// failure (core/tcp/collection_errors.h) as errored results, with their ids appended to `ids`; recorded
// in the cycle so the store (and a repair's replay of it) holds what the model learned. Nothing is
// copied for a cycle without such a test.
std::span<const tcp::MergedResult> with_collection_errors(std::span<const tcp::MergedResult> merged,
                                                          const tcp::Prioritizer& model,
                                                          std::vector<tcp::Prioritizer::TestId>& ids,
                                                          std::vector<tcp::MergedResult>& storage) {
  auto taken = tcp::collection_error_results(merged, model);
  if (taken.empty()) return merged;
  storage.reserve(merged.size() + taken.size());
  storage.assign(merged.begin(), merged.end());
  for (auto& r : taken) {
    ids.push_back(model.id_of(r.test));
    storage.push_back(std::move(r));
  }
  return storage;
}

// The rows of a learned cycle: its results (each with its runs before the cycle, from `base`), its
// counts, the histories and model `next` learned, and what it taught the change evidence. The evidence
// learns only from a change with keys (ChangeEvidence::learn); its blob is written as a checkpoint every
// kEvidenceCheckpointCycles such cycles, in between each cycle's row keeps what it taught (its changed
// files and its real failures' ids), so a commit does not rewrite megabytes. The agent's model likewise:
// a delta on the cycle's row, the whole blob as a checkpoint when model_checkpoint_due.
void record_learned(store::NewCycle& cycle, std::span<const tcp::MergedResult> learned_cycle,
                    std::span<const tcp::Prioritizer::TestId> ids, const tcp::ChangeSet& changes,
                    const ProjectModel& base, ProjectModel& next) {
  cycle.results.reserve(learned_cycle.size());
  std::uint32_t failures = 0;
  for (std::size_t k = 0; k < learned_cycle.size(); ++k) {
    const auto& m = learned_cycle[k];
    if (tcp::is_failure(m.verdict)) ++failures;
    cycle.results.push_back({m.test, m.verdict, m.duration, m.flaky, std::max<std::uint32_t>(m.attempts, 1)});
    const tcp::TestHistory* before = base.prioritizer.history_at(ids[k]);
    cycle.results.back().runs_before = before != nullptr ? before->runs : 0;
  }
  cycle.tests = static_cast<std::uint32_t>(learned_cycle.size());
  cycle.failures = failures;
  cycle.histories = history_records(next.prioritizer, learned_cycle);
  const bool taught = !changes.keys().empty();
  const bool checkpoint = taught && base.evidence_pending + 1 >= kEvidenceCheckpointCycles;
  next.evidence_pending = checkpoint ? 0 : base.evidence_pending + (taught ? 1 : 0);
  // The agent's model: what this cycle's training changed, or the whole model when a checkpoint is due.
  std::optional<std::vector<std::uint8_t>> delta;
  if (base.model_checkpoint_bytes > 0)
    delta = next.prioritizer.model().delta_bytes(base.prioritizer.model(), model_delta_limit(base));
  if (delta && !model_checkpoint_due(base, delta->size())) {
    cycle.model = model_record(next.prioritizer, next.version, checkpoint, false);
    next.model_delta_bytes = base.model_delta_bytes + delta->size();
    next.model_deltas = base.model_deltas + 1;
    cycle.model_delta = std::move(*delta);
  } else {
    cycle.model = model_record(next.prioritizer, next.version, checkpoint);
    next.model_checkpoint_bytes = cycle.model.model_blob.size();
    next.model_delta_bytes = 0;
    next.model_deltas = 0;
  }
  if (!cycle.changed_files.empty()) {
    for (const auto& m : learned_cycle)
      if (m.real_failure()) cycle.change_failures.push_back(next.prioritizer.id_of(m.test));
  }
  // The store refuses the commit (StoreErrorKind::stale_version) if another process committed a model of
  // this project since `base` was loaded; nothing is written then and the cached model is dropped,
  // so the client's retry trains on what is committed.
  cycle.base_model_version = base.version;
}

}  // namespace

ProjectService::ProjectService(store::Store& store, ModelCache& cache) : store_(store), cache_(cache) {}

IngestResult ProjectService::ingest_cycle(const std::string& project, const CycleRequest& request) {
  require_project_name(project);
  if (!is_canonical_changed_files(request.changed_files)) {
    CycleRequest canonical = request;
    return ingest_cycle(project, std::move(canonical));
  }
  return ingest_merged(project, request, cycle_content_hash(request), tcp::merge_retries(request.results));
}

IngestResult ProjectService::ingest_cycle(const std::string& project, CycleRequest&& request) {
  require_project_name(project);
  canonical_changed_files(request.changed_files);
  const std::string hash = cycle_content_hash(request);  // before the merge takes the results' names
  const auto merged = tcp::merge_retries_consuming(std::move(request.results));
  return ingest_merged(project, request, hash, merged);
}

IngestResult ProjectService::ingest_merged(const std::string& project, const CycleRequest& request,
                                           const std::string& content_hash,
                                           const std::vector<tcp::MergedResult>& merged) {
  auto lock = cache_.lock_for_write(project);
  // Under the project's write lock no other writer of this daemon can commit the project, and under
  // the store's project lock no other replica can (a no-op for SQLite, which one daemon owns), so
  // after the version check the model is the committed one. Whether the cycle id is new is decided
  // once, by the commit itself: a retry costs one training of the cycle, and the answer can never
  // disagree with the store.
  const auto t_lock = Clock::now();
  const store::ProjectLock replicas = store_.lock_project(project);
  const ProjectModelPtr base = current_model(lock, project);
  const double lock_ms = ms_since(t_lock);

  const auto t_eval = Clock::now();
  store::NewCycle cycle;
  cycle.project = project;
  cycle.client_id = request.cycle;
  cycle.content_hash = content_hash;
  cycle.revision = request.revision;
  cycle.executed_order = request.executed_order;
  // Each name looked up once: the evaluation, the learning and the results' runs_before share the ids.
  std::vector<tcp::Prioritizer::TestId> ids;
  ids.reserve(merged.size());
  for (const auto& m : merged) ids.push_back(base->prioritizer.id_of(m.test));
  std::optional<store::ServedOrder> served = store_.find_served_order(project, request.cycle);
  // The POST's own changed files are the cycle's; without any, those its served order was ranked with.
  cycle.changed_files = !request.changed_files.empty() ? request.changed_files
                        : served                       ? std::move(served->changed_files)
                                                       : std::vector<std::string>{};
  const tcp::ChangeSet changes(cycle.changed_files);
  // The change as training reads it, read once for the evaluation and the learning, and the priors'
  // orders the evaluation sorts, which the learning scores.
  const std::vector<tcp::ChangeSignal> signals = base->prioritizer.cycle_change_signals(merged, ids, changes);
  tcp::PriorOrders orders;
  cycle.evaluation =
      evaluate_cycle(merged, ids, served, base->prioritizer, changes, request.executed_order, signals, &orders);
  const double evaluate_ms = ms_since(t_eval);
  // Scored above without the tests that took over a collection error's failure: they did not run.
  std::vector<tcp::MergedResult> with_taken_over;
  const std::span<const tcp::MergedResult> learned_cycle =
      with_collection_errors(merged, base->prioritizer, ids, with_taken_over);

  auto next = std::make_shared<ProjectModel>(*base);  // learn on a copy: readers keep the committed one
  const auto t_train = Clock::now();
  // Tests that took over a collection error join the cycle: its change is read again over them.
  const tcp::LearnReport learned = with_taken_over.empty()
                                       ? next->prioritizer.learn(learned_cycle, ids, changes, signals, &orders)
                                       : next->prioritizer.learn(learned_cycle, ids, changes);
  const double train_seconds = std::chrono::duration<double>(Clock::now() - t_train).count();
  next->version = base->version + 1;
  record_learned(cycle, learned_cycle, ids, changes, *base, *next);

  const auto t_commit = Clock::now();
  IngestResult answer = commit_learned(lock, request, cycle, merged, std::move(next));
  if (!answer.created) return answer;
  answer.learned = learned;
  answer.train_seconds = train_seconds;
  log_event(spdlog::level::debug, "cycle trained",
            {{"project", project},
             {"cycle", request.cycle},
             {"tests", cycle.tests},
             {"failures", cycle.failures},
             {"pairs", learned.pairs_trained},
             {"lock_ms", lock_ms},
             {"evaluate_ms", evaluate_ms},
             {"train_ms", train_seconds * 1e3},
             {"commit_ms", ms_since(t_commit)}});
  return answer;
}

IngestResult ProjectService::commit_learned(ModelCache::WriteLock& lock, const CycleRequest& request,
                                            store::NewCycle& cycle, const std::vector<tcp::MergedResult>& merged,
                                            ProjectModelPtr next) {
  store::CommitOutcome outcome;
  try {
    outcome = store_.commit_cycle(cycle);
  } catch (const store::StoreError& e) {
    if (e.kind() == store::StoreErrorKind::stale_version) lock.invalidate();
    throw;
  }
  if (!outcome.committed) {
    if (outcome.cycle.content_hash != cycle.content_hash) {
      // The conflict path alone reads the stored cycle back, to say what differs.
      throw cycle_conflict(request.cycle,
                           describe_cycle_difference(request, merged, store_.cycle_results(cycle.project, request.cycle)));
    }
    return IngestResult{false, std::move(outcome.cycle), {}, 0.0};
  }
  lock.publish(std::move(next));
  if (commit_listener_) commit_listener_(cycle.project);
  return IngestResult{true, std::move(outcome.cycle), {}, 0.0};
}

ProjectModelPtr ProjectService::current_model(ModelCache::WriteLock& lock, std::string_view project) {
  ProjectModelPtr model = lock.current();
  if (!store_.shared()) return model;
  // Another replica may have committed since this one cached the model: reload when the stored
  // version differs (one indexed read; the reload happens once per foreign commit).
  if (store_.model_version(project).value_or(0) == model->version) return model;
  lock.invalidate();
  return lock.current();
}

ProjectModelPtr ProjectService::committed_model(std::string_view project) {
  if (store_.shared()) {
    // A replica serves what is committed, not what it cached: the stored version decides whether the
    // cached model is still current (an unknown project, e.g. deleted through another replica, has none).
    cache_.discard_unless(project, store_.model_version(project));
  }
  return cache_.get(project);
}

ProjectModelPtr ProjectService::model_or_cold(std::string_view project) {
  if (auto model = committed_model(project)) return model;
  static const ProjectModelPtr cold = std::make_shared<const ProjectModel>();
  return cold;
}

RankResult ProjectService::rank_with(const std::string& project, const ProjectModel& model,
                                     const util::NameList& tests, const RankAsk& ask,
                                     const tcp::ChangeSet& changes) const {
  RankResult result;
  result.cycle = ask.cycle;
  result.model_version = model.version;
  // Each name is looked up once; the ranking, the budget and the shards read the same histories.
  const std::vector<std::string_view> names = tests.views();
  const std::vector<const tcp::TestHistory*> found = model.prioritizer.histories_of(names);
  // New: never recorded. A test recorded only as skipped is known (it ranks last, Prioritizer::rank).
  const auto unknown = [&](std::size_t i) { return found[i] == nullptr; };
  for (std::size_t i = 0; i < tests.size(); ++i) result.unknown_tests += unknown(i) ? 1 : 0;
  // With no history for any of the tests there is no evidence to order by: the caller's own order
  // (the runner's collection order, which keeps its fixtures warm) is kept rather than a name order.
  // The plan first: an order a subset is cut from is ranked for its first failure (tcp::RankObjective).
  const SubsetPlan plan = plan_subset(project, model, ask);
  std::vector<std::size_t> ranking;
  if (result.unknown_tests == tests.size()) {
    ranking.resize(tests.size());
    for (std::size_t i = 0; i < ranking.size(); ++i) ranking[i] = i;
  } else {
    ranking = model.prioritizer.rank(names, found, changes, plan.objective());
  }
  // The selection is made over the whole request (a share is of all its tests), then put first, so the
  // limit keeps the selected tests.
  select(model, plan, found, ranking, result);
  const std::size_t n = ask.limit ? std::min(*ask.limit, ranking.size()) : ranking.size();
  if (result.selected) result.selected = std::min(*result.selected, n);
  result.order.reserve(n, n == tests.size() ? tests.name_bytes() : 0);
  for (std::size_t k = 0; k < n; ++k) {
    if (unknown(ranking[k])) result.new_tests.push_back(names[ranking[k]]);
    result.order.push_back(names[ranking[k]]);
  }
  if (ask.shards) {
    const std::size_t dealt = result.selected.value_or(result.order.size());
    std::vector<std::optional<double>> durations(dealt);
    for (std::size_t k = 0; k < dealt; ++k) {
      const tcp::TestHistory* h = found[ranking[k]];
      if (h != nullptr && h->known()) durations[k] = h->median_recent_duration();  // = expected_duration
    }
    auto& out = result.shards.emplace();
    out.reserve(*ask.shards);
    for (const tcp::Shard& s : tcp::deal_shards(durations, *ask.shards)) {
      RankShard shard;
      shard.expected_seconds = s.expected_seconds;
      shard.tests.reserve(s.tests.size());
      for (std::size_t k : s.tests) shard.tests.emplace_back(result.order[k]);
      out.push_back(std::move(shard));
    }
  }
  return result;
}

RankResult ProjectService::rank(const std::string& project, const PrioritizeRequest& request) {
  require_project_name(project);
  // The changed files as a set (the list is copied only when it is not in that form already).
  std::vector<std::string> canonical;
  const std::vector<std::string>* files = &request.changed_files;
  if (!is_canonical_changed_files(request.changed_files)) {
    canonical = request.changed_files;
    canonical_changed_files(canonical);
    files = &canonical;
  }
  const tcp::ChangeSet changes(*files);
  const RankAsk ask{request.cycle, request.time_budget, request.subset, std::nullopt, request.shards};
  if (!request.cycle) return rank_with(project, *model_or_cold(project), request.tests, ask, changes);
  return rank_and_serve(project, request.tests, ask, changes, *files);
}

RankResult ProjectService::rank_recent(const std::string& project, const PrioritizeQuery& query) {
  require_project_name(project);
  if (!store_.project_exists(project)) throw project_not_found(project);
  const util::NameList tests = util::NameList::of(store_.recent_tests(project, kRecentCycles));
  const RankAsk ask{query.cycle, query.time_budget, query.subset, query.limit, query.shards};
  if (!query.cycle) return rank_with(project, *model_or_cold(project), tests, ask, tcp::ChangeSet{});
  return rank_and_serve(project, tests, ask, tcp::ChangeSet{}, {});
}

RankResult ProjectService::rank_and_serve(const std::string& project, const util::NameList& tests, const RankAsk& ask,
                                          const tcp::ChangeSet& changes, std::span<const std::string> changed_files) {
  // A served order is a write: under the project's write lock, so it is ranked with the committed model
  // and cannot land after a delete of the project that model belonged to (which would re-create the
  // project with an order of a deleted model). Orders without a cycle id never wait.
  auto lock = cache_.lock_for_write(project);
  const store::ProjectLock replicas = store_.lock_project(project);
  const ProjectModelPtr model = current_model(lock, project);
  RankResult result = rank_with(project, *model, tests, ask, changes);
  // The order as answered (selected tests first): what the cycle's evaluation scores.
  store_.save_served_order(project, *ask.cycle, result.order.strings(), result.model_version, changed_files);
  return result;
}

store::CycleResults ProjectService::cycle(const std::string& project, const std::string& client_id) {
  require_project_name(project);
  if (!valid_cycle_id(client_id)) {
    throw invalid_field("cycle", "cycle must be 1 to " + std::to_string(kMaxCycleIdBytes) +
                                     " bytes of valid UTF-8 without control characters");
  }
  auto found = store_.cycle_results(project, client_id);
  if (!found) {
    if (!store_.project_exists(project)) throw project_not_found(project);
    throw ServiceError(ServiceErrorKind::cycle_not_found, "cycle",
                       "project '" + project + "' has no cycle '" + client_id + "'");
  }
  return std::move(*found);
}

std::vector<store::ProjectCounts> ProjectService::projects() { return store_.list_projects(); }

store::ProjectSummary ProjectService::summary(const std::string& project) {
  require_project_name(project);
  auto summary = store_.project_summary(project);
  if (!summary) throw project_not_found(project);
  return std::move(*summary);
}

std::vector<store::CycleEvaluation> ProjectService::evaluations(const std::string& project, std::size_t limit) {
  require_project_name(project);
  auto rows = store_.evaluations(project, limit);
  if (!rows) throw project_not_found(project);
  return std::move(*rows);
}

void ProjectService::delete_project(const std::string& project) {
  require_project_name(project);
  auto lock = cache_.lock_for_write(project);
  const store::ProjectLock replicas = store_.lock_project(project);
  const bool deleted = store_.delete_project(project);
  lock.forget();
  if (!deleted) throw project_not_found(project);
  if (delete_listener_) delete_listener_(project);
}

bool ProjectService::ready() {
  try {
    store_.ping();
    return true;
  } catch (const std::exception& e) {
    log_event(spdlog::level::warn, "readiness check failed", {{"error", e.what()}});
    return false;
  }
}

std::optional<std::uint64_t> ProjectService::database_bytes() {
  try {
    return store_.database_size().total();
  } catch (const std::exception& e) {
    // /metrics must still answer; the gauge has no sample (never a false 0) and the log says why.
    log_event(spdlog::level::warn, "database size unavailable", {{"error", e.what()}});
    return std::nullopt;
  }
}

ModelCacheStats ProjectService::cache_stats() const { return cache_.stats(); }

}  // namespace qprio::server
