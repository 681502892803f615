#include "server/test_views_http.h"

#include "server/api_error.h"
#include "server/api_requests.h"

namespace qprio::server {

namespace {

using nlohmann::json;

template <typename T>
json optional_json(const std::optional<T>& v) {
  return v ? json(*v) : json(nullptr);
}

}  // namespace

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

json test_summary_json(const TestSummary& t) {
  return {{"test", t.test},
          {"runs", t.runs},
          {"failures", t.failures},
          {"failure_rate", optional_json(t.failure_rate)},
          {"flaky_runs", t.flaky_runs},
          {"flip_rate", optional_json(t.flip_rate)},
          {"last_failure_cycle", optional_json(t.last_failure_cycle)},
          {"runs_since_failure", optional_json(t.runs_since_failure)},
          {"expected_duration", optional_json(t.expected_duration)},
          {"last_seen_cycle", optional_json(t.last_seen_cycle)}};
}

json tests_json(const std::string& project, const TestsQuery& query, const TestList& list) {
  json tests = json::array();
  for (const auto& t : list.tests) tests.push_back(test_summary_json(t));
  return {{"project", project},
          {"sort", std::string(kTestSortNames.name(query.sort))},
          {"total", list.total},
          {"tests", std::move(tests)}};
}

json test_detail_json(const std::string& project, const TestDetail& detail) {
  json out = test_summary_json(detail.summary);
  json results = json::array();
  for (const auto& r : detail.results) {
    results.push_back({{"cycle", r.cycle},
                       {"verdict", std::string(tcp::to_string(r.verdict))},
                       {"duration", r.duration},
                       {"flaky", r.flaky},
                       {"runs", r.runs}});
  }
  out["project"] = project;
  out["results"] = std::move(results);
  return out;
}

std::size_t parse_flaky_window(const httplib::Params& params) {
  if (auto window = query_param(params, "window")) return parse_count_param(*window, "window", 1, kMaxFlakyWindow);
  return kDefaultFlakyWindow;
}

json flaky_json(const std::string& project, std::size_t window, const std::vector<FlakyTest>& tests) {
  json list = json::array();
  for (const auto& t : tests) {
    json evidence = json::array();
    for (const auto& e : t.evidence) {
      if (e.other_cycle) {
        evidence.push_back({{"cycle", e.cycle},
                            {"reason", "revision"},
                            {"revision", optional_json(e.revision)},
                            {"other_cycle", *e.other_cycle}});
      } else {
        evidence.push_back({{"cycle", e.cycle}, {"reason", "reruns"}});
      }
    }
    list.push_back({{"test", t.test},
                    {"flaky_runs", t.flaky_runs},
                    {"runs", t.runs},
                    {"flaky_rate", t.flaky_rate},
                    {"last_flaky_cycle", t.last_flaky_cycle},
                    {"evidence", std::move(evidence)}});
  }
  return {{"project", project}, {"window", window}, {"tests", std::move(list)}};
}

}  // namespace qprio::server
