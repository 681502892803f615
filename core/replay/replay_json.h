// Replay JSON: the `qprio replay --json` summary object and the `--per-cycle` line, as nlohmann::json.
// Pure functions; thread-safe.
#pragma once

#include <nlohmann/json.hpp>

#include "core/replay/replay.h"

namespace qprio::replay {

// {cycles, cycles_with_failures, tests, rows, merged_rows, seconds, train_ms_per_cycle {median, p99},
//  rank_ms_per_cycle {median, p99}, and per ranker {apfd, apfdc, nrpa, nrpa6}}; undefined means are null.
nlohmann::json summary_to_json(const ReplaySummary& summary);

// {cycle, index, rows, tests, failures, rank_ms, train_ms, and per ranker {apfd, apfdc, nrpa, nrpa6}};
// nrpa6 is the cycle's NRPA when it ranked at least 6 tests, else null.
nlohmann::json cycle_to_json(const CycleRecord& record);

}  // namespace qprio::replay
