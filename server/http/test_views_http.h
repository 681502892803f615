// The HTTP side of the per-test views: GET .../tests and .../flaky query parameters to the service's
// TestsQuery and window (their answers are api_json.h's). Pure functions; thread-safe.
#pragma once

#include <httplib.h>

#include <cstddef>

#include "server/service/test_views.h"

namespace qprio::server {

// sort=name|failure_rate|flaky|duration|recent, limit=1..kMaxTestsLimit; throws ApiError 400 naming
// the parameter.
TestsQuery parse_tests_query(const httplib::Params& params);

// window=1..kMaxFlakyWindow (default kDefaultFlakyWindow); throws ApiError 400 naming it.
std::size_t parse_flaky_window(const httplib::Params& params);

}  // namespace qprio::server
