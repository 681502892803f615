// The HTTP side of the per-test views: GET .../tests query parameters to a TestsQuery, and the typed
// views to their JSON answers (field names documented in docs/API.md). The answers are written as text
// (JsonText), not built as a json tree: a 10,000-test list or a 1,000-cycle flaky window would be tens
// of thousands of tree nodes. Pure functions; thread-safe.
#pragma once

#include <httplib.h>
#include <cstddef>
#include <string>
#include <vector>

#include "server/service/test_views.h"

namespace qprio::server {

// sort=name|failure_rate|flaky|duration|recent, limit=1..kMaxTestsLimit; throws ApiError 400 naming
// the parameter.
TestsQuery parse_tests_query(const httplib::Params& params);

std::string tests_json(const std::string& project, const TestsQuery& query, const TestList& list);
std::string test_detail_json(const std::string& project, const TestDetail& detail);

// window=1..kMaxFlakyWindow (default kDefaultFlakyWindow); throws ApiError 400 naming it.
std::size_t parse_flaky_window(const httplib::Params& params);
std::string flaky_json(const std::string& project, std::size_t window, const std::vector<FlakyTest>& tests);

}  // namespace qprio::server
