// The /api/v1 endpoints of a real qpriod: the learning flow over many cycles, retries and conflicts,
// prioritize (POST/GET, budgets, formats), project views, delete, every validation error (with its
// status and error body, and that nothing was written), auth on writes, and the taxi endpoint.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "core/rl/rng.h"
#include "tests/support/api_calls.h"
#include "tests/support/daemon.h"

using nlohmann::json;
using qprio::testing::Daemon;
using qprio::testing::DaemonOptions;
using qprio::testing::post;

namespace {

json result(const std::string& test, const std::string& verdict, double duration) {
  return {{"test", test}, {"verdict", verdict}, {"duration", duration}};
}

// std::string("c").append(...) rather than "c" + ...: GCC 12 warns falsely (-Wrestrict) on the latter.
std::string client_id(int c) { return std::string("c").append(std::to_string(c)); }

json cycle_body(const std::string& id, json results) { return {{"cycle", id}, {"results", std::move(results)}}; }

json body_of(const httplib::Result& res) {
  EXPECT_TRUE(res);
  if (!res) return json();
  return json::parse(res->body);
}

void expect_error(const httplib::Result& res, int status, const std::string& code, const std::string& mention = {}) {
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, status) << res->body;
  EXPECT_EQ(res->get_header_value("Content-Type"), "application/json");
  const json body = json::parse(res->body);
  ASSERT_TRUE(body.contains("error")) << res->body;
  EXPECT_EQ(body["error"]["code"], code) << res->body;
  ASSERT_TRUE(body["error"]["message"].is_string());
  if (!mention.empty()) {
    EXPECT_NE(body["error"]["message"].get<std::string>().find(mention), std::string::npos) << res->body;
  }
}

// A synthetic suite: a few fragile tests fail often, the rest rarely; every cycle has a failure.
struct Suite {
  int tests = 30;
  std::vector<double> durations;
  qprio::rl::Rng rng{42};

  explicit Suite(int n) : tests(n) {
    for (int i = 0; i < n; ++i) durations.push_back(0.1 + static_cast<double>(rng.below(100)) / 10.0);
  }
  static std::string name(int i) { return "suite.Test" + std::to_string(i); }
  static bool fragile(int i) { return i % 10 == 7; }

  json results() {
    json out = json::array();
    bool any_failed = false;
    for (int i = 0; i < tests; ++i) {
      const bool failed = fragile(i) ? rng.uniform() < 0.6 : rng.uniform() < 0.01;
      any_failed = any_failed || failed;
      out.push_back(result(name(i), failed ? "failed" : "passed", durations[i]));
    }
    if (!any_failed) out[7]["verdict"] = "failed";
    return out;
  }
};

}  // namespace

class DaemonApi : public qprio::testing::DaemonBackendTest {};
INSTANTIATE_DAEMON_BACKENDS(DaemonApi);

TEST_P(DaemonApi, OrderImprovesAsHistoryAccumulates) {
  Daemon daemon(options());
  auto cli = daemon.client();
  cli.set_keep_alive(true);
  Suite suite(30);
  constexpr int kCycles = 30;
  for (int c = 0; c < kCycles; ++c) {
    auto res = post(cli, "/api/v1/projects/flow/cycles", cycle_body(client_id(c), suite.results()));
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 201) << res->body;
    const json answer = json::parse(res->body);
    EXPECT_EQ(answer["project"], "flow");
    EXPECT_EQ(answer["cycle"], client_id(c));
    EXPECT_EQ(answer["tests"], 30);
    EXPECT_EQ(answer["model_version"], c + 1);
    EXPECT_EQ(answer["evaluation"]["source"], "model");
    EXPECT_TRUE(answer["evaluation"]["apfd"].is_number());
  }
  const json evaluation = body_of(cli.Get("/api/v1/projects/flow/evaluation?limit=10000"));
  ASSERT_EQ(evaluation["cycles"].size(), static_cast<std::size_t>(kCycles));
  EXPECT_EQ(evaluation["cycles"][0]["cycle"], "c0");  // oldest first
  auto mean_apfd = [&](int from, int to) {
    double sum = 0;
    for (int c = from; c < to; ++c) sum += evaluation["cycles"][c]["apfd"].get<double>();
    return sum / (to - from);
  };
  const double early = mean_apfd(0, 3);
  const double late = mean_apfd(kCycles - 10, kCycles);
  EXPECT_GT(late, early + 0.1) << "early " << early << " late " << late;
  EXPECT_GT(late, 0.8);

  // The fragile tests lead the order for the next cycle.
  const json order = body_of(cli.Get("/api/v1/projects/flow/prioritize"));
  ASSERT_EQ(order["order"].size(), 30u);
  EXPECT_EQ(order["unknown_tests"], 0);
  EXPECT_EQ(order["model_version"], kCycles);
  // Within the first four: the agent may rank a rarely failing test that failed recently among them.
  int fragile_in_head = 0;
  for (int k = 0; k < 4; ++k) {
    const std::string first = order["order"][k];
    fragile_in_head += first == "suite.Test7" || first == "suite.Test17" || first == "suite.Test27";
  }
  EXPECT_EQ(fragile_in_head, 3) << order.dump();

  const json summary = body_of(cli.Get("/api/v1/projects/flow"));
  EXPECT_EQ(summary["project"], "flow");
  EXPECT_EQ(summary["cycles"], kCycles);
  EXPECT_EQ(summary["tests"], 30);
  EXPECT_EQ(summary["model_version"], kCycles);
  EXPECT_EQ(summary["last_cycle"], "c29");
  EXPECT_GE(summary["failures"].get<int>(), kCycles);
  EXPECT_EQ(summary["evaluation"]["cycles"], kCycles);
  for (const char* key : {"mean_apfd", "mean_apfdc", "mean_nrpa"}) EXPECT_TRUE(summary["evaluation"][key].is_number());

  const json recent = body_of(cli.Get("/api/v1/projects/flow/evaluation?limit=5"));
  ASSERT_EQ(recent["cycles"].size(), 5u);
  EXPECT_EQ(recent["cycles"][0]["cycle"], "c25");
  EXPECT_EQ(recent["cycles"][4]["cycle"], "c29");
  for (const char* key : {"cycle", "tests", "failures", "apfd", "apfdc", "nrpa", "source"}) {
    EXPECT_TRUE(recent["cycles"][0].contains(key)) << key;
  }
}

TEST_P(DaemonApi, RetryWithSameContentIs200AndWritesNothing) {
  Daemon daemon(options());
  auto cli = daemon.client();
  const json body = cycle_body("build-1", json::array({result("a", "passed", 1), result("b", "failed", 2)}));
  auto first = post(cli, "/api/v1/projects/p/cycles", body);
  ASSERT_TRUE(first);
  ASSERT_EQ(first->status, 201);
  auto again = post(cli, "/api/v1/projects/p/cycles", body);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status, 200);
  EXPECT_EQ(json::parse(again->body), json::parse(first->body));
  const json summary = body_of(cli.Get("/api/v1/projects/p"));
  EXPECT_EQ(summary["cycles"], 1);
  EXPECT_EQ(summary["model_version"], 1);
}

TEST_P(DaemonApi, RetryWithDifferentContentIs409) {
  Daemon daemon(options());
  auto cli = daemon.client();
  ASSERT_EQ(post(cli, "/api/v1/projects/p/cycles", cycle_body("b1", json::array({result("a", "passed", 1)})))->status,
            201);
  expect_error(post(cli, "/api/v1/projects/p/cycles", cycle_body("b1", json::array({result("a", "failed", 1)}))), 409,
               "cycle_conflict", "b1");
  const json summary = body_of(cli.Get("/api/v1/projects/p"));
  EXPECT_EQ(summary["cycles"], 1);
  EXPECT_EQ(summary["failures"], 0);
}

TEST_P(DaemonApi, EvaluationScoresTheServedOrderWhenPrioritizeNamedTheCycle) {
  Daemon daemon(options());
  auto cli = daemon.client();
  // The served order puts the failing test last: APFD of that order is 1 - 3/3 + 1/6.
  auto served = post(cli, "/api/v1/projects/p/prioritize", {{"tests", {"x", "y", "z"}}, {"cycle", "b7"}});
  ASSERT_TRUE(served);
  ASSERT_EQ(served->status, 200) << served->body;
  const json order = json::parse(served->body)["order"];
  const std::string last = order[2];
  json results = json::array();
  for (const auto& t : order) results.push_back(result(t, t == last ? "failed" : "passed", 1.0));
  const json answer = body_of(post(cli, "/api/v1/projects/p/cycles", cycle_body("b7", results)));
  EXPECT_EQ(answer["evaluation"]["source"], "served");
  EXPECT_NEAR(answer["evaluation"]["apfd"].get<double>(), 1.0 - 3.0 / 3.0 + 1.0 / 6.0, 1e-12);

  // Without a served order the model's own order is scored.
  const json other = body_of(post(cli, "/api/v1/projects/p/cycles", cycle_body("b8", results)));
  EXPECT_EQ(other["evaluation"]["source"], "model");
}

TEST_P(DaemonApi, NoFailuresGiveNullApfd) {
  Daemon daemon(options());
  auto cli = daemon.client();
  const json answer =
      body_of(post(cli, "/api/v1/projects/p/cycles", cycle_body("ok", json::array({result("a", "passed", 1)}))));
  EXPECT_TRUE(answer["evaluation"]["apfd"].is_null());
  EXPECT_TRUE(answer["evaluation"]["apfdc"].is_null());
  EXPECT_TRUE(answer["evaluation"]["nrpa"].is_number());
  EXPECT_EQ(answer["failures"], 0);
}

TEST_P(DaemonApi, RetriesInsideOneCycleMergeAndSkippedAreRecorded) {
  Daemon daemon(options());
  auto cli = daemon.client();
  const json answer = body_of(post(cli, "/api/v1/projects/p/cycles",
                                   cycle_body("r", json::array({result("a", "failed", 1), result("a", "passed", 1),
                                                                result("b", "skipped", 0), result("c", "error", 2)}))));
  EXPECT_EQ(answer["tests"], 3);
  EXPECT_EQ(answer["failures"], 2);
  const json summary = body_of(cli.Get("/api/v1/projects/p"));
  EXPECT_EQ(summary["tests"], 3);
  EXPECT_EQ(summary["failures"], 2);
}

json flaky_result(const std::string& test, const std::string& verdict, double duration) {
  json r = result(test, verdict, duration);
  r["flaky"] = true;
  return r;
}

TEST_P(DaemonApi, CycleReadBackGivesMergedResultsByName) {
  Daemon daemon(options());
  auto cli = daemon.client();
  const json posted = body_of(post(cli, "/api/v1/projects/p/cycles",
                                   cycle_body("r", json::array({result("b", "failed", 1), result("b", "passed", 0.5),
                                                                result("a", "skipped", 0), result("c", "error", 2)}))));
  auto res = cli.Get("/api/v1/projects/p/cycles/r");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  EXPECT_EQ(res->get_header_value("Content-Type"), "application/json");
  const json got = json::parse(res->body);
  EXPECT_EQ(got["project"], "p");
  EXPECT_EQ(got["cycle"], "r");
  EXPECT_EQ(got["tests"], 3);
  EXPECT_EQ(got["failures"], 2);
  EXPECT_EQ(got["model_version"], posted["model_version"]);
  const json expected = json::array({
      {{"test", "a"}, {"verdict", "skipped"}, {"duration", 0.0}, {"flaky", false}, {"runs", 1}},
      {{"test", "b"}, {"verdict", "failed"}, {"duration", 1.5}, {"flaky", true}, {"runs", 2}},
      {{"test", "c"}, {"verdict", "error"}, {"duration", 2.0}, {"flaky", false}, {"runs", 1}},
  });
  EXPECT_EQ(got["results"], expected);
}

TEST_P(DaemonApi, CycleReadBackOfUnknownProjectOrCycleIs404) {
  Daemon daemon(options());
  auto cli = daemon.client();
  expect_error(cli.Get("/api/v1/projects/nobody/cycles/r"), 404, "project_not_found", "nobody");
  ASSERT_EQ(post(cli, "/api/v1/projects/p/cycles", cycle_body("r", json::array({result("a", "passed", 1)})))->status,
            201);
  expect_error(cli.Get("/api/v1/projects/p/cycles/other"), 404, "cycle_not_found", "other");
  expect_error(cli.Post("/api/v1/projects/p/cycles/r", "{}", "application/json"), 405, "method_not_allowed");
}

TEST_P(DaemonApi, CycleReadBackFindsIdsWithSlashes) {
  Daemon daemon(options());
  auto cli = daemon.client();
  ASSERT_EQ(post(cli, "/api/v1/projects/p/cycles",
                 cycle_body("main/build 7", json::array({result("a", "passed", 1)})))->status,
            201);
  auto res = cli.Get("/api/v1/projects/p/cycles/main%2Fbuild%207");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  EXPECT_EQ(json::parse(res->body)["cycle"], "main/build 7");
  res = cli.Get("/api/v1/projects/p/cycles/main/build%207");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  EXPECT_EQ(json::parse(res->body)["results"].size(), 1u);
}

TEST_P(DaemonApi, FlakyPassIsStoredPassedAndFlaky) {
  Daemon daemon(options());
  auto cli = daemon.client();
  const json answer = body_of(post(cli, "/api/v1/projects/p/cycles",
                                   cycle_body("f", json::array({flaky_result("a", "passed", 3), result("b", "passed", 1),
                                                                flaky_result("c", "failed", 2)}))));
  EXPECT_EQ(answer["failures"], 1);
  const json got = body_of(cli.Get("/api/v1/projects/p/cycles/f"));
  ASSERT_EQ(got["results"].size(), 3u);
  EXPECT_EQ(got["results"][0],
            json({{"test", "a"}, {"verdict", "passed"}, {"duration", 3.0}, {"flaky", true}, {"runs", 1}}));
  EXPECT_EQ(got["results"][1]["flaky"], false);
  EXPECT_EQ(got["results"][2]["verdict"], "failed");
  EXPECT_EQ(got["results"][2]["flaky"], true);
}

TEST_P(DaemonApi, FlakyMarkIsPartOfTheRetryContent) {
  Daemon daemon(options());
  auto cli = daemon.client();
  const json marked = cycle_body("f", json::array({flaky_result("a", "passed", 1)}));
  ASSERT_EQ(post(cli, "/api/v1/projects/p/cycles", marked)->status, 201);
  EXPECT_EQ(post(cli, "/api/v1/projects/p/cycles", marked)->status, 200);
  expect_error(post(cli, "/api/v1/projects/p/cycles", cycle_body("f", json::array({result("a", "passed", 1)}))), 409,
               "cycle_conflict", "f");

  // flaky false (or null) is the same content as no flaky field at all.
  const json plain = cycle_body("g", json::array({result("a", "passed", 1)}));
  ASSERT_EQ(post(cli, "/api/v1/projects/p/cycles", plain)->status, 201);
  json explicit_false = plain;
  explicit_false["results"][0]["flaky"] = false;
  EXPECT_EQ(post(cli, "/api/v1/projects/p/cycles", explicit_false)->status, 200);
  json explicit_null = plain;
  explicit_null["results"][0]["flaky"] = nullptr;
  EXPECT_EQ(post(cli, "/api/v1/projects/p/cycles", explicit_null)->status, 200);
  expect_error(post(cli, "/api/v1/projects/p/cycles", cycle_body("g", json::array({flaky_result("a", "passed", 1)}))),
               409, "cycle_conflict", "g");
  EXPECT_EQ(body_of(cli.Get("/api/v1/projects/p/cycles/g"))["results"][0]["flaky"], false);
}

TEST_P(DaemonApi, PrioritizeUnknownProjectIsColdStartNotAnError) {
  Daemon daemon(options());
  auto cli = daemon.client();
  const json answer = body_of(post(cli, "/api/v1/projects/fresh/prioritize", {{"tests", {"t1", "t2", "t3", "t2"}}}));
  EXPECT_EQ(answer["project"], "fresh");
  EXPECT_EQ(answer["model_version"], 0);
  EXPECT_EQ(answer["unknown_tests"], 3);
  EXPECT_TRUE(answer["cycle"].is_null());
  ASSERT_EQ(answer["order"].size(), 3u);  // duplicates dropped
  EXPECT_FALSE(answer.contains("selected"));
  // Nothing was created by a prioritize that named no cycle.
  expect_error(cli.Get("/api/v1/projects/fresh"), 404, "project_not_found");
}

TEST_P(DaemonApi, TimeBudgetSelectsThePrefixThatFits) {
  Daemon daemon(options());
  auto cli = daemon.client();
  json results = json::array({result("a", "passed", 1.0), result("b", "passed", 2.0), result("c", "passed", 4.0)});
  for (int c = 0; c < 3; ++c) post(cli, "/api/v1/projects/p/cycles", cycle_body(client_id(c), results));
  const json answer = body_of(post(cli, "/api/v1/projects/p/prioritize", {{"tests", {"a", "b", "c"}}, {"time_budget", 3.5}}));
  ASSERT_TRUE(answer.contains("selected"));
  // Shorter tests first when nothing fails; 1 + 2 fits in 3.5, adding 4 does not.
  EXPECT_EQ(answer["order"], json({"a", "b", "c"}));
  EXPECT_EQ(answer["selected"], 2);
  // Nothing fits a zero budget: the selection is never empty, the first test is taken.
  const json zero = body_of(post(cli, "/api/v1/projects/p/prioritize", {{"tests", {"a", "b"}}, {"time_budget", 0}}));
  EXPECT_EQ(zero["selected"], 1);
  EXPECT_EQ(zero["subset"]["forced_first"], true);
}

TEST_P(DaemonApi, GetPrioritizeRanksRecentTestsWithFormatsAndLimits) {
  Daemon daemon(options());
  auto cli = daemon.client();
  expect_error(cli.Get("/api/v1/projects/none/prioritize"), 404, "project_not_found");
  json results = json::array({result("a", "passed", 3.0), result("b", "failed", 2.0), result("c", "passed", 1.0)});
  for (int c = 0; c < 3; ++c) post(cli, "/api/v1/projects/p/cycles", cycle_body(client_id(c), results));
  const json all = body_of(cli.Get("/api/v1/projects/p/prioritize"));
  ASSERT_EQ(all["order"].size(), 3u);
  EXPECT_EQ(all["order"][0], "b");
  EXPECT_EQ(all["model_version"], 3);

  const json limited = body_of(cli.Get("/api/v1/projects/p/prioritize?limit=2&format=json"));
  EXPECT_EQ(limited["order"].size(), 2u);

  auto text = cli.Get("/api/v1/projects/p/prioritize?format=text");
  ASSERT_TRUE(text);
  EXPECT_EQ(text->status, 200);
  EXPECT_NE(text->get_header_value("Content-Type").find("text/plain"), std::string::npos);
  std::string expected;
  for (const auto& t : all["order"]) expected += t.get<std::string>() + "\n";
  EXPECT_EQ(text->body, expected);

  auto budget = cli.Get("/api/v1/projects/p/prioritize?format=text&time_budget=2.5");
  ASSERT_TRUE(budget);
  EXPECT_EQ(budget->body, "b\n");

  // Naming a cycle stores the served order: the following POST is scored on it.
  const json named = body_of(cli.Get("/api/v1/projects/p/prioritize?cycle=c9"));
  EXPECT_EQ(named["cycle"], "c9");
  const json posted = body_of(post(cli, "/api/v1/projects/p/cycles", cycle_body("c9", results)));
  EXPECT_EQ(posted["evaluation"]["source"], "served");
}

TEST_P(DaemonApi, ListProjectsAndDelete) {
  Daemon daemon(options());
  auto cli = daemon.client();
  post(cli, "/api/v1/projects/alpha/cycles", cycle_body("1", json::array({result("a", "failed", 1)})));
  post(cli, "/api/v1/projects/beta/cycles", cycle_body("1", json::array({result("a", "passed", 1), result("b", "passed", 1)})));
  const json list = body_of(cli.Get("/api/v1/projects"));
  ASSERT_EQ(list["projects"].size(), 2u);
  EXPECT_EQ(list["projects"][0]["project"], "alpha");
  EXPECT_EQ(list["projects"][0]["cycles"], 1);
  EXPECT_EQ(list["projects"][0]["failures"], 1);
  EXPECT_EQ(list["projects"][1]["tests"], 2);

  auto del = cli.Delete("/api/v1/projects/alpha");
  ASSERT_TRUE(del);
  EXPECT_EQ(del->status, 200);
  expect_error(cli.Get("/api/v1/projects/alpha"), 404, "project_not_found");
  expect_error(cli.Get("/api/v1/projects/alpha/evaluation"), 404, "project_not_found");
  expect_error(cli.Delete("/api/v1/projects/alpha"), 404, "project_not_found");
  EXPECT_EQ(body_of(cli.Get("/api/v1/projects"))["projects"].size(), 1u);
  // A deleted project starts over.
  const json again = body_of(post(cli, "/api/v1/projects/alpha/cycles", cycle_body("1", json::array({result("a", "passed", 1)}))));
  EXPECT_EQ(again["model_version"], 1);
}

// ---- validation: status, error body, nothing written ----

class DaemonValidation : public ::testing::Test {
 protected:
  void SetUp() override {
    daemon_ = std::make_unique<Daemon>();
    cli_ = std::make_unique<httplib::Client>(daemon_->client());
    ASSERT_EQ(post(*cli_, "/api/v1/projects/p/cycles", cycle_body("base", json::array({result("a", "passed", 1)})))->status,
              201);
  }
  // The project is exactly as SetUp left it.
  void expect_unchanged() {
    const json summary = body_of(cli_->Get("/api/v1/projects/p"));
    EXPECT_EQ(summary["cycles"], 1);
    EXPECT_EQ(summary["tests"], 1);
    EXPECT_EQ(summary["model_version"], 1);
    EXPECT_EQ(body_of(cli_->Get("/api/v1/projects"))["projects"].size(), 1u);
  }
  void expect_cycle_rejected(const std::string& raw_body, int status, const std::string& code,
                             const std::string& mention = {}) {
    expect_error(cli_->Post("/api/v1/projects/p/cycles", raw_body, "application/json"), status, code, mention);
    expect_unchanged();
  }
  std::string one_result(const json& r) { return cycle_body("new", json::array({r})).dump(); }

  std::unique_ptr<Daemon> daemon_;
  std::unique_ptr<httplib::Client> cli_;
};

TEST_F(DaemonValidation, InvalidProjectNames) {
  for (const std::string& name : std::vector<std::string>{"-lead", ".hidden", std::string(129, 'a'), "sp%20ace", "b%C3%A4d", "semi;colon"}) {
    expect_error(post(*cli_, "/api/v1/projects/" + name + "/cycles", cycle_body("x", json::array({result("a", "passed", 1)}))),
                 400, "invalid_project");
  }
  expect_error(cli_->Get("/api/v1/projects/-x"), 400, "invalid_project");
  expect_error(post(*cli_, "/api/v1/projects/_x/prioritize", {{"tests", {"a"}}}), 400, "invalid_project");
  // 128 characters is still fine.
  EXPECT_EQ(post(*cli_, "/api/v1/projects/" + std::string(128, 'a') + "/prioritize", {{"tests", {"a"}}})->status, 200);
  expect_unchanged();
}

TEST_F(DaemonValidation, AFiniteButHugeDurationIsRefusedAndWritesNothing) {
  // 1e308 passes a finiteness check, but two of them overflow the cycle's time sum (it used to be a 500).
  expect_cycle_rejected(
      R"({"cycle":"1","results":[{"test":"a","verdict":"failed","duration":1e308},{"test":"b","verdict":"passed","duration":1e308}]})",
      400, "invalid_request", "results[0].duration must be at most 1e+07 seconds");
  expect_error(post(*cli_, "/api/v1/projects/p/prioritize", {{"tests", {"a"}}, {"time_budget", 1e300}}), 400,
               "invalid_request", "time_budget");
  expect_unchanged();
}

TEST_F(DaemonValidation, TestNames) {
  expect_cycle_rejected(one_result(result("", "passed", 1)), 400, "invalid_request", "results[0].test");
  expect_cycle_rejected(one_result(result(std::string(4097, 'x'), "passed", 1)), 400, "invalid_request", "results[0].test");
  expect_cycle_rejected(one_result({{"verdict", "passed"}, {"duration", 1}}), 400, "invalid_request", "results[0].test");
  expect_cycle_rejected(one_result({{"test", 5}, {"verdict", "passed"}, {"duration", 1}}), 400, "invalid_request", "results[0].test");
  // Invalid UTF-8 bytes inside a JSON string are refused by the parser, with the position.
  expect_cycle_rejected("{\"cycle\":\"new\",\"results\":[{\"test\":\"bad\xff\",\"verdict\":\"passed\",\"duration\":1}]}",
                        400, "invalid_json", "at byte");
  // A lone surrogate escape is not a character either.
  expect_cycle_rejected(R"({"cycle":"new","results":[{"test":"\ud800","verdict":"passed","duration":1}]})", 400,
                        "invalid_json");
  // 4096 bytes of multi-byte UTF-8 is accepted.
  std::string long_name;
  while (long_name.size() + 2 <= 4096) long_name += "\xc3\xa4";
  EXPECT_EQ(cli_->Post("/api/v1/projects/q/cycles", one_result(result(long_name, "passed", 1)), "application/json")->status,
            201);
}

TEST_F(DaemonValidation, Durations) {
  expect_cycle_rejected(one_result(result("a", "passed", -0.5)), 400, "invalid_request", "results[0].duration");
  expect_cycle_rejected(R"({"cycle":"new","results":[{"test":"a","verdict":"passed","duration":"1"}]})", 400,
                        "invalid_request", "results[0].duration");
  expect_cycle_rejected(R"({"cycle":"new","results":[{"test":"a","verdict":"passed","duration":1e999}]})", 400,
                        "invalid_json", "1e999");
  expect_cycle_rejected(R"({"cycle":"new","results":[{"test":"a","verdict":"passed"}]})", 400, "invalid_request",
                        "results[0].duration");
}

TEST_F(DaemonValidation, Verdicts) {
  expect_cycle_rejected(one_result(result("a", "flaky", 1)), 400, "invalid_request", "results[0].verdict");
  expect_cycle_rejected(one_result(result("a", "PASSED", 1)), 400, "invalid_request", "results[0].verdict");
  // The second result is bad: the first is not written either.
  expect_cycle_rejected(cycle_body("new", json::array({result("ok", "passed", 1), result("b", "nope", 1)})).dump(), 400,
                        "invalid_request", "results[1].verdict");
}

TEST_F(DaemonValidation, FlakyMustBeABoolean) {
  for (const char* bad : {"1", "\"true\"", "0", "[]", "{}"}) {
    json r = result("a", "passed", 1);
    r["flaky"] = json::parse(bad);
    expect_cycle_rejected(cycle_body("new", json::array({result("ok", "passed", 1), result("b", "passed", 1),
                                                          result("c", "passed", 1), r}))
                              .dump(),
                          400, "invalid_request", "results[3].flaky");
  }
}

TEST_F(DaemonValidation, Features) {
  json r = result("a", "passed", 1);
  r["features"] = {{"complexity", "high"}};
  expect_cycle_rejected(one_result(r), 400, "invalid_request", "features.complexity");
  r["features"] = json::array({1, 2});
  expect_cycle_rejected(one_result(r), 400, "invalid_request", "features");
  r["features"] = {{"complexity", 3.5}};
  EXPECT_EQ(cli_->Post("/api/v1/projects/p/cycles", one_result(r), "application/json")->status, 201);
}

TEST_F(DaemonValidation, BodyShape) {
  expect_cycle_rejected("[]", 400, "invalid_request", "object");
  expect_cycle_rejected(R"({"results":[]})", 400, "invalid_request", "cycle");
  expect_cycle_rejected(R"({"cycle":"x"})", 400, "invalid_request", "results");
  expect_cycle_rejected(R"({"cycle":7,"results":[]})", 400, "invalid_request", "cycle");
  expect_cycle_rejected(R"({"cycle":"","results":[]})", 400, "invalid_request", "cycle");
  expect_cycle_rejected(R"({"cycle":"x","results":{}})", 400, "invalid_request", "results");
  expect_cycle_rejected(R"({"cycle":"x","results":[7]})", 400, "invalid_request", "results[0]");
  expect_cycle_rejected("", 400, "invalid_json");
}

TEST_F(DaemonValidation, MalformedJsonNamesThePosition) {
  expect_cycle_rejected(R"({"cycle":"x","results":[{"test":"a",]})", 400, "invalid_json", "at byte 37");
  expect_cycle_rejected(R"({"cycle":"x")", 400, "invalid_json", "at byte");
}

// A top-level number or literal is read whole by both endpoints (the JSON library alone takes "false3" for
// false and "4-" for 4): malformed JSON, named at its first byte; valid JSON of another kind is no object.
TEST_F(DaemonValidation, ATopLevelLiteralOrNumberWithTrailingBytesIsMalformed) {
  expect_cycle_rejected("false3", 400, "invalid_json", "at byte 1: invalid literal 'false3'");
  expect_cycle_rejected("4-", 400, "invalid_json", "at byte 1: invalid number '4-'");
  expect_cycle_rejected("1 2", 400, "invalid_json", "at byte 3: unexpected trailing content");
  expect_cycle_rejected("false", 400, "invalid_request", "object");
  expect_error(cli_->Post("/api/v1/projects/p/prioritize", "false3", "application/json"), 400, "invalid_json",
               "invalid literal 'false3'");
  expect_error(cli_->Post("/api/v1/projects/p/prioritize", "4-", "application/json"), 400, "invalid_json",
               "invalid number '4-'");
  expect_unchanged();
}

TEST_F(DaemonValidation, TooManyResults) {
  // 1,000,001 entries fit in the default body limit only as bare numbers: the count is checked first.
  std::string body = R"({"cycle":"x","results":[0)";
  body.reserve(body.size() + 2'000'010);
  for (int i = 0; i < 1'000'000; ++i) body += ",0";
  body += "]}";
  expect_cycle_rejected(body, 400, "invalid_request", "at most 1000000");
}

TEST_F(DaemonValidation, DeepNestingIsRefusedWithoutCrashing) {
  const std::string deep = std::string(200000, '[') + std::string(200000, ']');
  expect_cycle_rejected(deep, 400, "invalid_json", "nested deeper");
  const std::string deep_objects = R"({"cycle":"x","results":[{"test":"a","verdict":"passed","duration":1,"features":)" +
                                   std::string(100000, '[') + "]}]}";
  expect_cycle_rejected(deep_objects, 400, "invalid_json", "nested deeper");
  // Brackets inside strings are not nesting.
  json r = result(std::string(100, '[') + "name", "passed", 1);
  EXPECT_EQ(cli_->Post("/api/v1/projects/p/cycles", one_result(r), "application/json")->status, 201);
  auto health = cli_->Get("/healthz");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
}

TEST_F(DaemonValidation, PrioritizeInputs) {
  auto prio = [&](const json& body) { return post(*cli_, "/api/v1/projects/p/prioritize", body); };
  expect_error(prio({{"tests", "a"}}), 400, "invalid_request", "tests");
  expect_error(prio(json::object()), 400, "invalid_request", "tests");
  expect_error(prio({{"tests", {"a", ""}}}), 400, "invalid_request", "tests[1]");
  expect_error(prio({{"tests", {"a"}}, {"time_budget", -1}}), 400, "invalid_request", "time_budget");
  expect_error(prio({{"tests", {"a"}}, {"time_budget", "5m"}}), 400, "invalid_request", "time_budget");
  expect_error(prio({{"tests", {"a"}}, {"cycle", 3}}), 400, "invalid_request", "cycle");
  expect_error(cli_->Get("/api/v1/projects/p/prioritize?format=xml"), 400, "invalid_request", "format");
  expect_error(cli_->Get("/api/v1/projects/p/prioritize?limit=0"), 400, "invalid_request", "limit");
  expect_error(cli_->Get("/api/v1/projects/p/prioritize?limit=ten"), 400, "invalid_request", "limit");
  expect_error(cli_->Get("/api/v1/projects/p/prioritize?time_budget=-3"), 400, "invalid_request", "time_budget");
  expect_error(cli_->Get("/api/v1/projects/p/evaluation?limit=10001"), 400, "invalid_request", "limit");
  expect_error(cli_->Get("/api/v1/projects/p/evaluation?limit=0"), 400, "invalid_request", "limit");
  EXPECT_EQ(cli_->Get("/api/v1/projects/p/evaluation?limit=10000")->status, 200);
  // A rejected prioritize naming a cycle stores no served order.
  expect_error(prio({{"tests", {"a", ""}}, {"cycle", "later"}}), 400, "invalid_request");
  const json answer = body_of(post(*cli_, "/api/v1/projects/p/cycles", cycle_body("later", json::array({result("a", "failed", 1)}))));
  EXPECT_EQ(answer["evaluation"]["source"], "model");
}

TEST(DaemonApiAuth, WritesWithoutTokenAreRefusedAndNothingIsWritten) {
  Daemon daemon(DaemonOptions::with_env({{"QPRIO_TOKEN", "tok"}}));
  auto anonymous = daemon.client();
  auto authed = daemon.client("tok");
  expect_error(post(anonymous, "/api/v1/projects/p/cycles", cycle_body("1", json::array({result("a", "passed", 1)}))), 401,
               "unauthorized");
  expect_error(post(anonymous, "/api/v1/projects/p/prioritize", {{"tests", {"a"}}, {"cycle", "1"}}), 401, "unauthorized");
  expect_error(anonymous.Delete("/api/v1/projects/p"), 401, "unauthorized");
  expect_error(anonymous.Get("/api/v1/benchmarks/taxi?episodes=10"), 401, "unauthorized");
  EXPECT_EQ(body_of(authed.Get("/api/v1/projects"))["projects"].size(), 0u);
  auto ok = post(authed, "/api/v1/projects/p/cycles", cycle_body("1", json::array({result("a", "passed", 1)})));
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->status, 201);
}

// ---- taxi ----

TEST(DaemonTaxi, GetAndPostRunTheBenchmark) {
  Daemon daemon;
  auto cli = daemon.client();
  const json get = body_of(cli.Get("/api/v1/benchmarks/taxi?episodes=3000&seed=5"));
  for (const char* key : {"episodes", "success_rate", "mean_steps", "optimal_mean_steps", "optimal_fraction",
                          "mean_return", "eval_episodes", "eval_success_rate", "eval_mean_steps", "train_steps",
                          "train_seconds", "train_steps_per_second", "learning_curve", "hyperparameters"}) {
    EXPECT_TRUE(get.contains(key)) << key;
  }
  EXPECT_EQ(get["episodes"], 3000);
  EXPECT_EQ(get["hyperparameters"]["seed"], 5);
  EXPECT_NEAR(get["optimal_mean_steps"].get<double>(), 13.07, 1e-9);

  const json posted = body_of(post(cli, "/api/v1/benchmarks/taxi", {{"episodes", 3000}, {"seed", 5}}));
  // Same core function, same seed: everything but the timings agrees.
  for (const char* key : {"success_rate", "mean_steps", "optimal_fraction", "train_steps", "learning_curve", "hyperparameters"}) {
    EXPECT_EQ(posted[key], get[key]) << key;
  }
}

TEST(DaemonTaxi, OutOfRangeValuesAre400NamingTheField) {
  Daemon daemon;
  auto cli = daemon.client();
  expect_error(cli.Get("/api/v1/benchmarks/taxi?alpha=2"), 400, "invalid_request", "alpha");
  expect_error(cli.Get("/api/v1/benchmarks/taxi?episodes=0"), 400, "invalid_request", "episodes");
  expect_error(cli.Get("/api/v1/benchmarks/taxi?gamma=abc"), 400, "invalid_request", "gamma");
  expect_error(post(cli, "/api/v1/benchmarks/taxi", {{"epsilon_decay", 1.5}}), 400, "invalid_request", "epsilon_decay");
  expect_error(post(cli, "/api/v1/benchmarks/taxi", {{"episodes", "many"}}), 400, "invalid_request", "episodes");
  expect_error(cli.Post("/api/v1/benchmarks/taxi", "{\"alpha\":", "application/json"), 400, "invalid_json");
}

TEST_P(DaemonApi, MetricsCountIngestedCyclesAndTrainingTime) {
  Daemon daemon(options());
  auto cli = daemon.client();
  cli.set_keep_alive(true);
  for (int c = 0; c < 3; ++c) post(cli, "/api/v1/projects/m/cycles", cycle_body(client_id(c), json::array({result("a", "failed", 1), result("b", "passed", 2)})));
  post(cli, "/api/v1/projects/m/cycles", cycle_body(client_id(0), json::array({result("a", "failed", 1), result("b", "passed", 2)})));  // a retry: not ingested again
  auto res = cli.Get("/metrics");
  ASSERT_TRUE(res);
  EXPECT_NE(res->body.find("\nqpriod_cycles_ingested_total 3\n"), std::string::npos) << res->body;
  EXPECT_NE(res->body.find("\nqpriod_training_seconds_count 3\n"), std::string::npos) << res->body;
  EXPECT_NE(res->body.find("qpriod_http_requests_total{route=\"/api/v1/projects/{project}/cycles\",method=\"POST\",status=\"201\"} 3"),
            std::string::npos)
      << res->body;
  EXPECT_NE(res->body.find("qpriod_http_requests_total{route=\"/api/v1/projects/{project}/cycles\",method=\"POST\",status=\"200\"} 1"),
            std::string::npos)
      << res->body;
  EXPECT_EQ(res->body.find("qpriod_database_size_bytes 0\n"), std::string::npos) << res->body;
}
