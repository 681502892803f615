// ApiRoutes::handle in-process over a real ProjectService and store: status codes, bodies, content types and the error JSON shape of every route.
#include <gtest/gtest.h>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include <string>

#include "server/http/api_routes.h"
#include "server/runtime/metrics.h"
#include "server/http/router.h"
#include "tests/support/server_fixture.h"

namespace qprio::server {
namespace {

using nlohmann::json;

class ApiRoutesTest : public ::testing::Test {
 protected:
  ApiResponse call(std::string_view method, const std::string& path, std::string_view body = {},
                   const httplib::Params& params = {}) {
    const auto route = match_route(path);
    if (!route) {
      ADD_FAILURE() << "no route for " << path;
      return {};
    }
    if (!route->allows(method)) ADD_FAILURE() << method << " is not allowed on " << path;
    return routes.handle(*route, method, params, body);
  }

  ApiResponse post_cycle(const std::string& project, const std::string& body) {
    return call("POST", "/api/v1/projects/" + project + "/cycles", body);
  }

  // Expects `status` with the error body {"error":{"code","message"}} and returns the message.
  static std::string expect_error(const ApiResponse& r, int status, const std::string& code) {
    EXPECT_EQ(r.status, status) << r.body;
    EXPECT_EQ(r.content_type, "application/json");
    const json body = json::parse(r.body, nullptr, false);
    EXPECT_TRUE(body.is_object()) << r.body;
    if (!body.is_object() || !body.contains("error")) return {};
    EXPECT_EQ(body.size(), 1u) << r.body;
    const json& error = body["error"];
    EXPECT_TRUE(error.is_object()) << r.body;
    EXPECT_EQ(error.size(), 2u) << r.body;
    EXPECT_EQ(error.value("code", ""), code) << r.body;
    EXPECT_TRUE(error.contains("message") && error["message"].is_string()) << r.body;
    return error.value("message", "");
  }

  static json body_of(const ApiResponse& r) { return json::parse(r.body); }

  static std::string cycle_body(const std::string& cycle, const std::string& failing = "t1") {
    json results = json::array();
    for (const char* t : {"t0", "t1", "t2"}) {
      results.push_back({{"test", t}, {"verdict", failing == t ? "failed" : "passed"}, {"duration", 1.0}});
    }
    return json{{"cycle", cycle}, {"results", results}}.dump();
  }

  qprio::testing::ServerStack stack;
  Metrics metrics;
  ApiRoutes routes{*stack.service, metrics};
};

TEST_F(ApiRoutesTest, HealthzAnswersOk) {
  const auto r = call("GET", "/healthz");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.content_type, "application/json");
  EXPECT_EQ(body_of(r)["status"], "ok");
}

TEST_F(ApiRoutesTest, ReadyzAnswersReadyForAnOpenDatabase) {
  const auto r = call("GET", "/readyz");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(body_of(r)["status"], "ready");
}

TEST_F(ApiRoutesTest, MetricsArePrometheusTextCountingCreatedCyclesOnly) {
  ASSERT_EQ(post_cycle("alpha", cycle_body("c1")).status, 201);
  ASSERT_EQ(post_cycle("alpha", cycle_body("c1")).status, 200);  // a retry trains nothing
  const auto r = call("GET", "/metrics");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.content_type, "text/plain; version=0.0.4; charset=utf-8");
  EXPECT_NE(r.body.find("qpriod_cycles_ingested_total 1\n"), std::string::npos) << r.body;
  EXPECT_NE(r.body.find("qpriod_projects_cached 1\n"), std::string::npos) << r.body;
  EXPECT_NE(r.body.find("# TYPE qpriod_database_size_bytes gauge"), std::string::npos);
  EXPECT_EQ(r.body.find("qpriod_database_size_bytes 0\n"), std::string::npos) << "the database has bytes";
}

TEST_F(ApiRoutesTest, PostCycleAnswers201ThenTheSameBodyWith200ForARetry) {
  const auto created = post_cycle("alpha", cycle_body("c1"));
  EXPECT_EQ(created.status, 201) << created.body;
  EXPECT_EQ(created.content_type, "application/json");
  const json body = body_of(created);
  EXPECT_EQ(body["project"], "alpha");
  EXPECT_EQ(body["cycle"], "c1");
  EXPECT_EQ(body["tests"], 3);
  EXPECT_EQ(body["failures"], 1);
  EXPECT_EQ(body["model_version"], 1);
  EXPECT_EQ(body["evaluation"]["source"], "model");
  EXPECT_TRUE(body["evaluation"]["apfd"].is_number());

  const auto retry = post_cycle("alpha", cycle_body("c1"));
  EXPECT_EQ(retry.status, 200) << retry.body;
  EXPECT_EQ(body_of(retry), body);
}

TEST_F(ApiRoutesTest, RetryWithDifferentResultsIs409CycleConflict) {
  ASSERT_EQ(post_cycle("alpha", cycle_body("c1", "t1")).status, 201);
  const std::string message = expect_error(post_cycle("alpha", cycle_body("c1", "t2")), 409, "cycle_conflict");
  EXPECT_NE(message.find("c1"), std::string::npos) << message;
  EXPECT_EQ(body_of(call("GET", "/api/v1/projects/alpha"))["cycles"], 1);
}

TEST_F(ApiRoutesTest, AModelCommittedBehindTheCachesBackIs503AndTheRetrySucceeds) {
  ASSERT_EQ(post_cycle("alpha", cycle_body("c1")).status, 201);
  {
    StoreModelRepository other_repository(*stack.store);
    ModelCache other_cache(other_repository);
    ProjectService other(*stack.store, other_cache);
    other.ingest_cycle("alpha", qprio::testing::uniform_cycle("c2", 3, {"t0"}));
  }
  const std::string message = expect_error(post_cycle("alpha", cycle_body("c3")), 503, "not_ready");
  EXPECT_NE(message.find("retry"), std::string::npos) << message;
  const auto retry = post_cycle("alpha", cycle_body("c3"));
  EXPECT_EQ(retry.status, 201) << retry.body;
  EXPECT_EQ(body_of(retry)["model_version"], 3);
}

TEST_F(ApiRoutesTest, InvalidJsonIs400InvalidJson) {
  const std::string message = expect_error(post_cycle("alpha", R"({"cycle": "c1", )"), 400, "invalid_json");
  EXPECT_NE(message.find("at byte"), std::string::npos) << message;
  expect_error(post_cycle("alpha", ""), 400, "invalid_json");
  expect_error(post_cycle("alpha", std::string(100, '[')), 400, "invalid_json");
  EXPECT_TRUE(stack.service->projects().empty());
}

TEST_F(ApiRoutesTest, MissingFieldsAre400NamingTheField) {
  EXPECT_NE(expect_error(post_cycle("alpha", R"({"results":[]})"), 400, "invalid_request").find("cycle is required"),
            std::string::npos);
  EXPECT_NE(expect_error(post_cycle("alpha", R"({"cycle":"c1"})"), 400, "invalid_request").find("results is required"),
            std::string::npos);
  const std::string message = expect_error(
      post_cycle("alpha", R"({"cycle":"c1","results":[{"test":"a","verdict":"passed","duration":1},{"test":"b","verdict":"passed"}]})"),
      400, "invalid_request");
  EXPECT_NE(message.find("results[1].duration is required"), std::string::npos) << message;
  EXPECT_TRUE(stack.service->projects().empty());
}

TEST_F(ApiRoutesTest, BadVerdictIs400) {
  const std::string message =
      expect_error(post_cycle("alpha", R"({"cycle":"c1","results":[{"test":"a","verdict":"broken","duration":1}]})"), 400,
                   "invalid_request");
  EXPECT_NE(message.find("results[0].verdict"), std::string::npos) << message;
}

TEST_F(ApiRoutesTest, NegativeDurationIs400AndNaNIsNotJson) {
  const std::string message =
      expect_error(post_cycle("alpha", R"({"cycle":"c1","results":[{"test":"a","verdict":"passed","duration":-0.5}]})"), 400,
                   "invalid_request");
  EXPECT_NE(message.find("results[0].duration must be finite and >= 0"), std::string::npos) << message;
  expect_error(post_cycle("alpha", R"({"cycle":"c1","results":[{"test":"a","verdict":"passed","duration":NaN}]})"), 400,
               "invalid_json");
  expect_error(post_cycle("alpha", R"({"cycle":"c1","results":[{"test":"a","verdict":"passed","duration":1e999}]})"), 400,
               "invalid_json");
  EXPECT_TRUE(stack.service->projects().empty());
}

TEST_F(ApiRoutesTest, InvalidProjectNameIsCheckedBeforeTheBody) {
  expect_error(post_cycle("-bad", "not json"), 400, "invalid_project");
  expect_error(call("GET", "/api/v1/projects/bad%20name"), 400, "invalid_project");
  expect_error(call("GET", "/api/v1/projects/-x/prioritize", {}, {{"limit", "0"}}), 400, "invalid_project");
  expect_error(call("DELETE", "/api/v1/projects/_x"), 400, "invalid_project");
}

TEST_F(ApiRoutesTest, UnknownProjectIs404ProjectNotFound) {
  expect_error(call("GET", "/api/v1/projects/nobody"), 404, "project_not_found");
  expect_error(call("HEAD", "/api/v1/projects/nobody"), 404, "project_not_found");
  expect_error(call("DELETE", "/api/v1/projects/nobody"), 404, "project_not_found");
  expect_error(call("GET", "/api/v1/projects/nobody/evaluation"), 404, "project_not_found");
  expect_error(call("GET", "/api/v1/projects/nobody/prioritize"), 404, "project_not_found");
  expect_error(call("GET", "/api/v1/projects/nobody/cycles/c1"), 404, "project_not_found");
}

TEST_F(ApiRoutesTest, UnknownCycleIs404CycleNotFound) {
  ASSERT_EQ(post_cycle("alpha", cycle_body("c1")).status, 201);
  expect_error(call("GET", "/api/v1/projects/alpha/cycles/c2"), 404, "cycle_not_found");
}

TEST_F(ApiRoutesTest, GetCycleReadsBackAnIdWithSlashes) {
  ASSERT_EQ(post_cycle("alpha", cycle_body("refs/heads/main/7")).status, 201);
  const auto r = call("GET", "/api/v1/projects/alpha/cycles/refs/heads/main/7");
  ASSERT_EQ(r.status, 200) << r.body;
  const json body = body_of(r);
  EXPECT_EQ(body["cycle"], "refs/heads/main/7");
  ASSERT_EQ(body["results"].size(), 3u);
  EXPECT_EQ(body["results"][1]["test"], "t1");
  EXPECT_EQ(body["results"][1]["verdict"], "failed");
  EXPECT_EQ(body["results"][1]["runs"], 1);
  EXPECT_EQ(body["results"][1]["flaky"], false);
}

TEST_F(ApiRoutesTest, PostPrioritizeRanksAnyProjectAndRecordsTheServedOrder) {
  const auto cold = call("POST", "/api/v1/projects/newbie/prioritize", R"({"tests":["a","b","a"]})");
  ASSERT_EQ(cold.status, 200) << cold.body;
  const json cold_body = body_of(cold);
  EXPECT_EQ(cold_body["model_version"], 0);
  EXPECT_EQ(cold_body["order"].size(), 2u);
  EXPECT_EQ(cold_body["unknown_tests"], 2);
  EXPECT_TRUE(cold_body["cycle"].is_null());
  EXPECT_FALSE(cold_body.contains("selected"));

  ASSERT_EQ(post_cycle("alpha", cycle_body("c1")).status, 201);
  const auto served =
      call("POST", "/api/v1/projects/alpha/prioritize", R"({"tests":["t0","t1","t2"],"cycle":"c2","time_budget":100})");
  ASSERT_EQ(served.status, 200) << served.body;
  EXPECT_EQ(body_of(served)["cycle"], "c2");
  EXPECT_EQ(body_of(served)["selected"], 3);
  const auto next = post_cycle("alpha", cycle_body("c2"));
  ASSERT_EQ(next.status, 201);
  EXPECT_EQ(body_of(next)["evaluation"]["source"], "served");
}

TEST_F(ApiRoutesTest, PostPrioritizeRefusalsAre400) {
  expect_error(call("POST", "/api/v1/projects/alpha/prioritize", "{"), 400, "invalid_json");
  expect_error(call("POST", "/api/v1/projects/alpha/prioritize", R"({"tests":[1]})"), 400, "invalid_request");
  expect_error(call("POST", "/api/v1/projects/alpha/prioritize", R"({"tests":[],"time_budget":-1})"), 400,
               "invalid_request");
}

TEST_F(ApiRoutesTest, GetPrioritizeAsTextIsPlainTextOneTestPerLine) {
  ASSERT_EQ(post_cycle("alpha", cycle_body("c1")).status, 201);
  const auto json_answer = call("GET", "/api/v1/projects/alpha/prioritize");
  ASSERT_EQ(json_answer.status, 200);
  EXPECT_EQ(json_answer.content_type, "application/json");
  const json order = body_of(json_answer)["order"];
  ASSERT_EQ(order.size(), 3u);

  const auto text = call("GET", "/api/v1/projects/alpha/prioritize", {}, {{"format", "text"}});
  EXPECT_EQ(text.status, 200);
  EXPECT_EQ(text.content_type, "text/plain; charset=utf-8");
  EXPECT_EQ(text.body, order[0].get<std::string>() + "\n" + order[1].get<std::string>() + "\n" +
                           order[2].get<std::string>() + "\n");

  const auto limited = call("GET", "/api/v1/projects/alpha/prioritize", {}, {{"format", "text"}, {"limit", "1"}});
  EXPECT_EQ(limited.body, order[0].get<std::string>() + "\n");
  const auto budget = call("GET", "/api/v1/projects/alpha/prioritize", {}, {{"format", "text"}, {"time_budget", "0"}});
  EXPECT_EQ(budget.status, 200);
  EXPECT_EQ(budget.body, order[0].get<std::string>() + "\n");  // nothing fits in a zero budget: never empty, the first runs
}

TEST_F(ApiRoutesTest, GetPrioritizeWithBadParametersIs400) {
  ASSERT_EQ(post_cycle("alpha", cycle_body("c1")).status, 201);
  expect_error(call("GET", "/api/v1/projects/alpha/prioritize", {}, {{"format", "xml"}}), 400, "invalid_request");
  expect_error(call("GET", "/api/v1/projects/alpha/prioritize", {}, {{"limit", "0"}}), 400, "invalid_request");
  expect_error(call("GET", "/api/v1/projects/alpha/prioritize", {}, {{"time_budget", "soon"}}), 400,
               "invalid_request");
}

TEST_F(ApiRoutesTest, EvaluationLimitOutOfRangeIs400) {
  ASSERT_EQ(post_cycle("alpha", cycle_body("c1")).status, 201);
  for (const char* bad : {"0", "10001", "ten"}) {
    SCOPED_TRACE(bad);
    const std::string message =
        expect_error(call("GET", "/api/v1/projects/alpha/evaluation", {}, {{"limit", bad}}), 400, "invalid_request");
    EXPECT_NE(message.find("limit must be an integer in 1..10000"), std::string::npos) << message;
  }
}

TEST_F(ApiRoutesTest, EvaluationListsTheNewestCyclesOldestFirst) {
  for (const char* c : {"c1", "c2", "c3"}) ASSERT_EQ(post_cycle("alpha", cycle_body(c)).status, 201);
  const auto r = call("GET", "/api/v1/projects/alpha/evaluation", {}, {{"limit", "2"}});
  ASSERT_EQ(r.status, 200) << r.body;
  const json body = body_of(r);
  ASSERT_TRUE(body.is_object()) << r.body;
  ASSERT_TRUE(body.contains("cycles")) << r.body;
  const json rows = body["cycles"];
  ASSERT_TRUE(rows.is_array()) << r.body;
  ASSERT_EQ(rows.size(), 2u) << r.body;
  EXPECT_EQ(rows[0]["cycle"], "c2");
  EXPECT_EQ(rows[1]["cycle"], "c3");
}

TEST_F(ApiRoutesTest, ProjectsSummaryAndDelete) {
  ASSERT_EQ(post_cycle("beta", cycle_body("c1")).status, 201);
  ASSERT_EQ(post_cycle("alpha", cycle_body("c1")).status, 201);
  const json list = body_of(call("GET", "/api/v1/projects"));
  ASSERT_EQ(list["projects"].size(), 2u);
  EXPECT_EQ(list["projects"][0]["project"], "alpha");

  const json summary = body_of(call("GET", "/api/v1/projects/alpha"));
  EXPECT_EQ(summary["project"], "alpha");
  EXPECT_EQ(summary["cycles"], 1);
  EXPECT_EQ(summary["model_version"], 1);
  EXPECT_EQ(summary["last_cycle"], "c1");
  EXPECT_EQ(summary["evaluation"]["cycles"], 1);

  const auto deleted = call("DELETE", "/api/v1/projects/alpha");
  EXPECT_EQ(deleted.status, 200);
  EXPECT_EQ(body_of(deleted), (json{{"project", "alpha"}, {"deleted", true}}));
  expect_error(call("GET", "/api/v1/projects/alpha"), 404, "project_not_found");
  EXPECT_EQ(body_of(call("GET", "/api/v1/projects"))["projects"].size(), 1u);
}

TEST_F(ApiRoutesTest, TaxiWithABadParameterIs400NamingIt) {
  const std::string get_message =
      expect_error(call("GET", "/api/v1/benchmarks/taxi", {}, {{"episodes", "0"}}), 400, "invalid_request");
  EXPECT_NE(get_message.find("episodes"), std::string::npos) << get_message;
  const std::string post_message = expect_error(call("POST", "/api/v1/benchmarks/taxi", R"({"alpha":2})"), 400,
                                                "invalid_request");
  EXPECT_NE(post_message.find("alpha"), std::string::npos) << post_message;
  expect_error(call("GET", "/api/v1/benchmarks/taxi", {}, {{"nonsense", "1"}}), 400, "invalid_request");
  expect_error(call("POST", "/api/v1/benchmarks/taxi", "[1"), 400, "invalid_json");
  expect_error(call("POST", "/api/v1/benchmarks/taxi", "[]"), 400, "invalid_request");
}

TEST_F(ApiRoutesTest, TaxiRunsASmallSeededBenchmarkDeterministically) {
  const std::string body = R"({"episodes":20,"max_steps":20,"eval_episodes":2,"seed":7})";
  const auto first = call("POST", "/api/v1/benchmarks/taxi", body);
  ASSERT_EQ(first.status, 200) << first.body;
  EXPECT_EQ(first.content_type, "application/json");
  const auto again = call("GET", "/api/v1/benchmarks/taxi", {},
                          {{"episodes", "20"}, {"max_steps", "20"}, {"eval_episodes", "2"}, {"seed", "7"}});
  ASSERT_EQ(again.status, 200) << again.body;
  json a = body_of(first);
  json b = body_of(again);
  // Timings differ between runs; everything learned from the seed does not.
  for (json* j : {&a, &b}) {
    for (auto it = j->begin(); it != j->end();) {
      if (it.key().find("second") != std::string::npos) {
        it = j->erase(it);
      } else {
        ++it;
      }
    }
  }
  EXPECT_EQ(a, b);
}

}  // namespace
}  // namespace qprio::server
