#include "core/replay/subset_json.h"

#include <optional>
#include <string>

namespace qprio::replay {

namespace {

nlohmann::json value_or_null(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); }

}  // namespace

nlohmann::json subset_options_to_json(const SubsetOptions& o) {
  const bool share = o.mode == SubsetMode::share;
  nlohmann::json out = {{"mode", share ? "share" : "confidence"}, {share ? "share" : "confidence", o.value},
                        {"full_every", o.full_every}};
  if (!share) out["confidence_cycles"] = o.confidence_cycles;
  return out;
}

nlohmann::json subset_ranker_to_json(const SubsetRankerSummary& s) {
  nlohmann::json windows = nlohmann::json::array();
  for (const SubsetWindow& w : s.windows) windows.push_back({{"failing_cycles", w.failing_cycles}, {"caught", w.caught}});
  return {{"subset_caught", value_or_null(s.caught())},
          {"subset_missed_failures", s.missed_failures},
          {"subset_cycles_to_find", value_or_null(s.cycles_to_find())},
          {"subset_time_saved", value_or_null(s.time_saved())},
          {"subset_expected_share", value_or_null(s.expected_share())},
          {"subset_failing_cycles", s.failing_cycles},
          {"subset_caught_cycles", s.caught_cycles},
          {"subset_found_later", s.found_later},
          {"subset_never_found", s.never_found},
          {"subset_full_runs", s.full_runs},
          {"subset_everything_runs", s.everything_runs},
          {"subset_forced_first", s.forced_first},
          {"subset_selected_tests", s.selected_tests},
          {"subset_ranked_tests", s.ranked_tests},
          {"subset_confidence_share", value_or_null(s.confidence_share())},
          {"subset_min_window_caught", value_or_null(s.min_full_window())},
          {"subset_windows", std::move(windows)}};
}

void add_subset_json(nlohmann::json& out, const SubsetSummary& summary, std::span<const Ranker> rankers) {
  out["subset"] = subset_options_to_json(summary.options);
  for (Ranker r : rankers) out[std::string(to_string(r))].update(subset_ranker_to_json(summary.of(r)));
}

}  // namespace qprio::replay
