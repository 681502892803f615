// ProjectService's reads for the dashboard (server/ui): the next order with its reasons, the model's
// figures, the per-cycle series, the detection curve and the project overview.
#include <algorithm>

#include "server/service/project_service.h"
#include "server/service/service_error.h"
#include "server/service/test_views.h"
#include "server/service/validation.h"
#include "server/store/store.h"

namespace qprio::server {

namespace {

// The share of `shares` (ascending) that is <= x. The small slack keeps a failure found at exactly x
// (e.g. the last test, share 1) from falling past a grid point by rounding.
double found_by(const std::vector<double>& shares, double x) {
  if (shares.empty()) return 1.0;
  const auto n = std::upper_bound(shares.begin(), shares.end(), x + 1e-12) - shares.begin();
  return static_cast<double>(n) / static_cast<double>(shares.size());
}

}  // namespace

NextOrder ProjectService::next_order(const std::string& project, std::size_t limit) {
  require_project_name(project);
  if (!store_.project_exists(project)) throw project_not_found(project);
  const std::vector<std::string> tests = store_.recent_tests(project, kRecentCycles);
  const ProjectModelPtr model = model_or_cold(project);
  // The next cycle runs on the change of the newest order served but not posted yet: the order and the
  // reasons read its changed files, as the prioritize call that served it did.
  std::optional<store::PendingChange> pending = store_.pending_change(project);
  const tcp::ChangeSet changes(pending ? std::move(pending->changed_files) : std::vector<std::string>{});
  // The same ranking GET prioritize answers: one model snapshot for the order and the reasons.
  const RankResult ranked =
      rank_with(project, *model, util::NameList::of(tests), RankAsk{std::nullopt, std::nullopt, {}, limit, std::nullopt},
                changes);
  NextOrder next;
  next.model_version = ranked.model_version;
  next.tests = tests.size();
  if (pending) next.pending_cycle = std::move(pending->cycle);
  next.changed_files = changes.size();
  next.order.reserve(ranked.order.size());
  const std::uint64_t now = model->prioritizer.cycles_seen();
  std::vector<tcp::ChangeSignal> signals;
  if (!changes.empty()) {
    const std::vector<std::string_view> shown = ranked.order.views();
    signals = model->prioritizer.change_signals_of(shown, model->prioritizer.histories_of(shown), changes);
  }
  for (std::size_t k = 0; k < ranked.order.size(); ++k) {
    const std::string_view test = ranked.order[k];
    NextOrderEntry entry;
    entry.test = std::string(test);
    entry.expected_duration = model->prioritizer.expected_duration(test);
    const tcp::TestHistory* h = model->prioritizer.history(test);
    entry.new_test = h == nullptr;  // as new_tests: a test recorded only as skipped is known, not new
    if (h != nullptr) {
      entry.last_failure_cycles_ago = h->cycles_since_failure(now);
      entry.runs_since_failure = summarize_test(test, *h).runs_since_failure;
      entry.failures_last_10 = h->failures_in_last(10);
      entry.flaky_runs = h->flaky_runs;
    }
    if (!signals.empty()) {
      const tcp::ChangeSignal& signal = signals[k];
      entry.own_file_changed = signal.own;
      if (signal.co_failure > 0.0) {
        entry.co_failure = NextOrderEntry::CoFailure{std::string(signal.co_key), signal.co_rate.failures,
                                                     signal.co_rate.changes};
      }
    }
    next.order.push_back(std::move(entry));
  }
  return next;
}

ModelInfo ProjectService::model_info(const std::string& project) {
  require_project_name(project);
  if (!store_.project_exists(project)) throw project_not_found(project);
  const ProjectModelPtr model = model_or_cold(project);
  ModelInfo info;
  info.version = model->version;
  info.cycles_seen = model->prioritizer.cycles_seen();
  info.failing_cycles = model->prioritizer.model().failing_cycles;
  info.pairs_trained = model->prioritizer.model().pairs_trained;
  info.known_tests = model->prioritizer.known_tests();
  info.config = model->prioritizer.config();
  return info;
}

std::vector<store::CycleSeriesRow> ProjectService::series(const std::string& project, std::size_t limit) {
  require_project_name(project);
  auto rows = store_.cycle_series(project, limit);
  if (!rows) throw project_not_found(project);
  return std::move(*rows);
}

DetectionCurve ProjectService::detection_curve(const std::string& project, std::size_t cycles, std::size_t steps) {
  require_project_name(project);
  const auto rows = store_.detections(project, cycles);
  if (!rows) throw project_not_found(project);
  DetectionCurve curve;
  curve.cycles = rows->size();
  for (const auto& row : *rows) curve.failures += row.failures;
  curve.x.resize(steps + 1);
  curve.qprio.assign(steps + 1, 0.0);
  curve.baseline.assign(steps + 1, 0.0);
  curve.optimal.assign(steps + 1, 0.0);
  for (std::size_t k = 0; k <= steps; ++k) {
    const double x = k == steps ? 1.0 : static_cast<double>(k) / static_cast<double>(steps);
    curve.x[k] = x;
    if (rows->empty()) continue;
    double q = 0.0, b = 0.0, o = 0.0;
    for (const auto& row : *rows) {
      q += found_by(row.points.qprio, x);
      b += found_by(row.points.baseline, x);
      o += found_by(row.points.optimal, x);
    }
    const double n = static_cast<double>(rows->size());
    curve.qprio[k] = q / n;
    curve.baseline[k] = b / n;
    curve.optimal[k] = o / n;
  }
  return curve;
}

std::vector<store::ProjectOverview> ProjectService::overview(std::size_t failing_window) {
  return store_.overview(failing_window);
}

}  // namespace qprio::server
