// API JSON: the response bodies of the /api/v1 endpoints, built from the project service's typed
// results. The one place that decides field names and shapes of answers (documented in docs/API.md).
// Pure functions; thread-safe.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "server/service/project_service.h"
#include "server/store/records.h"

namespace qprio::server {

nlohmann::json cycle_json(const store::StoredCycle& cycle);            // POST cycles answer
nlohmann::json cycle_results_json(const store::CycleResults& found);   // GET cycles/{cycle}
// The prioritize answer as its JSON text (an order can hold a million names: written without a json tree).
std::string rank_json(const std::string& project, const RankResult& result);
nlohmann::json projects_json(const std::vector<store::ProjectCounts>& projects);
nlohmann::json summary_json(const store::ProjectSummary& summary);
nlohmann::json evaluations_json(const std::vector<store::CycleEvaluation>& rows);
// GET/PUT settings: {"full_every": N}.
nlohmann::json settings_json(const store::ProjectSettings& settings);
// GET subsets (docs/API.md).
nlohmann::json subsets_json(const std::string& project, const SubsetsReport& report);
// The text form of a ranking: one test per line, the selected prefix when a budget was given.
std::string rank_text(const RankResult& result);

}  // namespace qprio::server
