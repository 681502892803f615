#include "server/http/test_views_http.h"

#include "server/http/api_error.h"
#include "server/http/query_params.h"

namespace qprio::server {

TestsQuery parse_tests_query(const httplib::Params& params) {
  TestsQuery query;
  if (auto sort = query_param(params, "sort")) {
    const auto parsed = kTestSortNames.parse(*sort);
    if (!parsed) throw bad_request("sort must be name, failure_rate, flaky, duration or recent, got '" + *sort + "'");
    query.sort = *parsed;
  }
  if (auto limit = query_param(params, "limit")) query.limit = parse_count_param(*limit, "limit", 1, kMaxTestsLimit);
  return query;
}

std::size_t parse_flaky_window(const httplib::Params& params) {
  if (auto window = query_param(params, "window")) return parse_count_param(*window, "window", 1, kMaxFlakyWindow);
  return kDefaultFlakyWindow;
}

}  // namespace qprio::server
