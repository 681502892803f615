// Subset replay JSON: the `subset_*` keys `qprio replay --subset/--confidence --json` adds to each ranker's
// object, and the top-level "subset" object saying what was simulated. Pure functions; thread-safe.
#pragma once

#include <nlohmann/json.hpp>

#include "core/replay/subset_replay.h"

namespace qprio::replay {

// {"mode": "share"|"confidence", "share"|"confidence": x, "full_every": N, "confidence_cycles": N}
nlohmann::json subset_options_to_json(const SubsetOptions& options);

// One ranker's keys: subset_caught, subset_missed_failures, subset_cycles_to_find, subset_time_saved (the
// four every history reports), then subset_expected_share (the share of expected time selected, as the
// rankers knew it), subset_failing_cycles, subset_caught_cycles, subset_found_later,
// subset_never_found, subset_full_runs, subset_everything_runs, subset_forced_first, subset_selected_tests,
// subset_ranked_tests, subset_confidence_share (mean chosen share), subset_min_window_caught and
// subset_windows [{failing_cycles, caught}]; undefined shares are null.
nlohmann::json subset_ranker_to_json(const SubsetRankerSummary& summary);

// Adds the keys above to out[ranker] for every ranker in `rankers`, and out["subset"].
void add_subset_json(nlohmann::json& out, const SubsetSummary& summary, std::span<const Ranker> rankers);

}  // namespace qprio::replay
