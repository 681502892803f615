// What differs between a POSTed cycle and the cycle already recorded under its id: the detail of the
// 409 a retried job gets ("durations of 3 tests differ, verdicts equal"). Computed only on the conflict
// path, from the stored cycle read back once; the hot path compares content hashes alone.
// Pure function of its arguments; thread-safe.
#pragma once

#include <optional>
#include <span>
#include <string>

#include "core/tcp/result.h"
#include "server/service/requests.h"
#include "server/store/records.h"

namespace qprio::server {

// The differences, joined by "; " (e.g. "tests differ: 2 added, 1 missing; verdicts of 1 test differ"),
// of `request` (its results merged as `merged`, its changed files canonical) against `stored`; never
// empty: when none of the stored fields differs, it says that what is not stored (features, files,
// retries) must. `stored` empty (the cycle was deleted meanwhile) says so. request.results is not read
// (it may have been moved from).
std::string describe_cycle_difference(const CycleRequest& request, std::span<const tcp::MergedResult> merged,
                                      const std::optional<store::CycleResults>& stored);

}  // namespace qprio::server
