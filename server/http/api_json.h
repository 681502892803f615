// API JSON: the answer bodies of the /api/v1 endpoints, written from the project service's typed
// results. The one place that decides the answers' field names and shapes (documented in docs/API.md):
// api_json.cpp (cycles, prioritize, projects, settings, subsets), api_json_tests.cpp (the per-test
// views), api_json_dashboard.cpp (the dashboard's reads); the error body {"error":{"code","message"}}
// is api_error.h's. The large answers are written as text (server/http/json_text.h), byte for byte as a
// json tree's dump would write them. Pure functions; thread-safe.
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "server/service/project_service.h"
#include "server/store/records.h"

namespace qprio::server {

// GET /healthz, /readyz: {"status": STATUS}.
std::string status_json(std::string_view status);
nlohmann::json cycle_json(const store::StoredCycle& cycle);            // POST cycles answer
nlohmann::json cycle_results_json(const store::CycleResults& found);   // GET cycles/{cycle}
// The prioritize answer as its JSON text (an order can hold a million names: written without a json tree).
std::string rank_json(const std::string& project, const RankResult& result);
nlohmann::json projects_json(const std::vector<store::ProjectCounts>& projects);
nlohmann::json summary_json(const store::ProjectSummary& summary);
// DELETE .../{project}.
nlohmann::json deleted_json(const std::string& project);
nlohmann::json evaluations_json(const std::vector<store::CycleEvaluation>& rows);
// GET/PUT settings: {"full_every": N}.
nlohmann::json settings_json(const store::ProjectSettings& settings);
// GET subsets (docs/API.md).
nlohmann::json subsets_json(const std::string& project, const SubsetsReport& report);
// The text form of a ranking: one test per line, the selected prefix when a budget was given.
std::string rank_text(const RankResult& result);

// The per-test views (api_json_tests.cpp), as text: a 10,000-test list or a 1,000-cycle flaky window
// would be tens of thousands of tree nodes.
std::string tests_json(const std::string& project, const TestsQuery& query, const TestList& list);
std::string test_detail_json(const std::string& project, const TestDetail& detail);
std::string flaky_json(const std::string& project, std::size_t window, const std::vector<FlakyTest>& tests);

// The dashboard's reads (api_json_dashboard.cpp). `window`: the failing cycles the overview's means cover.
nlohmann::json overview_json(const std::vector<store::ProjectOverview>& rows, std::size_t window);
nlohmann::json next_order_json(const std::string& project, const NextOrder& next);
nlohmann::json model_json(const std::string& project, const ModelInfo& model);
nlohmann::json series_json(const std::vector<store::CycleSeriesRow>& rows);
nlohmann::json detection_json(const DetectionCurve& curve);

}  // namespace qprio::server
