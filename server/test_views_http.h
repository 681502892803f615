// The HTTP side of the per-test views: GET .../tests query parameters to a TestsQuery, and the typed
// views to their JSON answers (field names documented in docs/API.md). Pure functions; thread-safe.
#pragma once

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "server/test_views.h"

namespace qprio::server {

// sort=name|failure_rate|flaky|duration|recent, limit=1..kMaxTestsLimit; throws ApiError 400 naming
// the parameter.
TestsQuery parse_tests_query(const httplib::Params& params);

nlohmann::json test_summary_json(const TestSummary& test);
nlohmann::json tests_json(const std::string& project, const TestsQuery& query, const TestList& list);
nlohmann::json test_detail_json(const std::string& project, const TestDetail& detail);

// window=1..kMaxFlakyWindow (default kDefaultFlakyWindow); throws ApiError 400 naming it.
std::size_t parse_flaky_window(const httplib::Params& params);
nlohmann::json flaky_json(const std::string& project, std::size_t window, const std::vector<FlakyTest>& tests);

}  // namespace qprio::server
