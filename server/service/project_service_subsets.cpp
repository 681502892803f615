// ProjectService's subsets: how a prioritize answer selects (a time budget, a share of the request's
// expected time, a confidence target read from the project's failing cycles, full runs), the project's
// settings, and GET .../subsets, the report of what each subset would have caught.
#include <algorithm>
#include <memory>

#include "core/tcp/subset.h"
#include "server/service/project_service.h"
#include "server/service/service_error.h"
#include "server/store/store.h"
#include "server/service/validation.h"

namespace qprio::server {

namespace {

constexpr double kReportConfidences[] = {0.8, 0.9, 0.95};

std::string ordinal(std::uint64_t n) {
  const std::uint64_t tens = n % 100, ones = n % 10;
  const char* suffix = (tens >= 11 && tens <= 13) ? "th" : ones == 1 ? "st" : ones == 2 ? "nd" : ones == 3 ? "rd" : "th";
  return std::to_string(n).append(suffix);
}

// "every 5th cycle runs everything: this is cycle 10"
std::string cadence_reason(std::uint64_t every, std::uint64_t cycle) {
  std::string reason = every == 1 ? std::string("every cycle") : std::string("every ").append(ordinal(every)).append(" cycle");
  return reason.append(" runs everything: this is cycle ").append(std::to_string(cycle));
}

}  // namespace

ProjectService::SubsetPlan ProjectService::plan_subset(const std::string& project, const ProjectModel& model,
                                                       const RankAsk& ask) const {
  SubsetPlan plan;
  const SubsetFields& f = ask.subset;
  if (f.full_every) {
    plan.full_every = *f.full_every;
  } else {
    const auto settings = store_.project_settings(project);
    plan.full_every = settings && settings->full_every ? *settings->full_every : default_full_every_;
  }
  // The cycle this answer is for: the next one the project records (retries of it get the same answer).
  const std::uint64_t cycle = model.prioritizer.cycles_seen() + 1;
  if (f.full) {
    plan.full_run_reason = f.full_reason.value_or("the request asked for a full run");
  } else if (plan.full_every > 0 && cycle % plan.full_every == 0) {
    plan.full_run_reason = cadence_reason(plan.full_every, cycle);
  }
  if (!ask.time_budget && !f.time_share && !f.confidence) return plan;
  SubsetInfo& info = plan.info.emplace();
  if (ask.time_budget) {
    info.time_budget = ask.time_budget;
    plan.budget_seconds = ask.time_budget;
  } else if (f.time_share) {
    info.time_share = f.time_share;
    info.share = *f.time_share;
  } else {
    info.confidence = f.confidence;
    const std::size_t wanted = f.confidence_cycles.value_or(tcp::kDefaultConfidenceCycles);
    info.requested_cycles = wanted;
    const auto cycles = store_.subset_cycles(project, wanted).value_or(std::vector<store::SubsetCycle>{});
    const std::vector<double> firsts = first_failure_shares(cycles);
    info.cycles = firsts.size();
    if (firsts.size() < tcp::kMinConfidenceCycles) {
      plan.everything = true;
      info.reason = too_few_cycles_reason(firsts.size());
    } else {
      info.share = tcp::share_for_confidence(firsts, *f.confidence);
    }
  }
  if (plan.full_run_reason) {
    plan.everything = true;
    info.reason = *plan.full_run_reason;
  }
  return plan;
}

void ProjectService::select(const ProjectModel& model, const SubsetPlan& plan,
                            const std::vector<const tcp::TestHistory*>& found, std::vector<std::size_t>& ranking,
                            RankResult& result) const {
  result.full_every = plan.full_every;
  result.full_run_reason = plan.full_run_reason;
  if (!plan.info && !plan.full_run_reason) return;
  // A test recorded only as skipped (a history without runs) will not run: never bought, and 0 s.
  std::vector<double> expected(ranking.size());
  const auto runnable = std::make_unique<bool[]>(ranking.size());
  double total = 0.0;
  for (std::size_t k = 0; k < ranking.size(); ++k) {
    const tcp::TestHistory* h = found[ranking[k]];
    runnable[k] = h == nullptr || h->known();
    expected[k] = runnable[k] ? model.prioritizer.expected_duration(h) : 0.0;
    total += expected[k];
  }
  tcp::Selection chosen;
  if (plan.full_run_reason || plan.everything) {
    chosen = tcp::select_all(expected);
  } else {
    const double budget = plan.budget_seconds ? *plan.budget_seconds : plan.info->share * total;
    chosen = tcp::fill_time_budget(expected, budget, std::span<const bool>(runnable.get(), ranking.size()));
  }
  // Selected first, each part in priority order.
  std::vector<std::size_t> reordered;
  reordered.reserve(ranking.size());
  std::vector<char> taken(ranking.size(), 0);
  for (std::size_t k : chosen.positions) {
    reordered.push_back(ranking[k]);
    taken[k] = 1;
  }
  for (std::size_t k = 0; k < ranking.size(); ++k)
    if (!taken[k]) reordered.push_back(ranking[k]);
  ranking = std::move(reordered);
  result.selected = chosen.positions.size();
  if (!plan.info) return;
  SubsetInfo& info = result.subset.emplace(*plan.info);
  info.expected_seconds = chosen.expected_seconds;
  info.total_expected_seconds = total;
  info.share = total > 0.0 ? std::min(1.0, chosen.expected_seconds / total)
               : ranking.empty() ? 1.0
                                 : static_cast<double>(chosen.positions.size()) / static_cast<double>(ranking.size());
  info.forced_first = chosen.forced_first;
}

store::ProjectSettings ProjectService::settings(const std::string& project) {
  require_project_name(project);
  auto stored = store_.project_settings(project);
  if (!stored) throw project_not_found(project);
  if (!stored->full_every) stored->full_every = 0;  // never set (the daemon's --full-every applies)
  return *stored;
}

store::ProjectSettings ProjectService::save_settings(const std::string& project, const SettingsRequest& request) {
  require_project_name(project);
  store::ProjectSettings settings;
  settings.full_every = request.full_every;
  store_.save_project_settings(project, settings);
  return settings;
}

SubsetsReport ProjectService::subsets(const std::string& project, const SubsetsQuery& query) {
  require_project_name(project);
  auto cycles = store_.subset_cycles(project, query.cycles);
  if (!cycles) throw project_not_found(project);
  SubsetsReport report;
  report.cycles = cycles->size();
  report.requested_cycles = query.cycles;
  for (double share : query.shares) report.shares.push_back(subset_figures(*cycles, share));
  const std::vector<double> firsts = first_failure_shares(*cycles);
  if (firsts.size() < tcp::kMinConfidenceCycles) report.confidence_reason = too_few_cycles_reason(firsts.size());
  for (double target : kReportConfidences) {
    if (report.confidence_reason) {
      report.confidence.emplace_back(target, SubsetFigures{});
    } else {
      report.confidence.emplace_back(target, subset_figures(*cycles, tcp::share_for_confidence(firsts, target)));
    }
  }
  return report;
}

}  // namespace qprio::server
