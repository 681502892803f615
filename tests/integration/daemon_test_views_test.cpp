// GET /api/v1/projects/{project}/tests and .../tests/{test} of a real qpriod: the recorded figures of
// each test (with nulls where a value does not exist yet), every sort order, the limit, one test's
// newest 100 results, percent-decoded ids with '/', 404s, 400s naming the parameter, and auth.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "tests/support/daemon.h"

using nlohmann::json;
using qprio::testing::Daemon;
using qprio::testing::DaemonOptions;

namespace {

json result(const std::string& test, const std::string& verdict, double duration, bool flaky = false) {
  json r = {{"test", test}, {"verdict", verdict}, {"duration", duration}};
  if (flaky) r["flaky"] = true;
  return r;
}

httplib::Result post_cycle(httplib::Client& cli, const std::string& project, const std::string& id, json results) {
  // `{result(...)}` with one element is an array for GCC but a copy of the element for Clang (CWG 2137).
  if (!results.is_array()) results = json::array({std::move(results)});
  const json body = {{"cycle", id}, {"results", std::move(results)}};
  return cli.Post("/api/v1/projects/" + project + "/cycles", body.dump(), "application/json");
}

json get_json(httplib::Client& cli, const std::string& path) {
  auto res = cli.Get(path);
  EXPECT_TRUE(res) << path;
  if (!res) return json();
  EXPECT_EQ(res->status, 200) << path << ": " << res->body;
  return json::parse(res->body);
}

void expect_error(const httplib::Result& res, int status, const std::string& code, const std::string& mention = {}) {
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, status) << res->body;
  const json body = json::parse(res->body);
  ASSERT_TRUE(body.contains("error")) << res->body;
  EXPECT_EQ(body["error"]["code"], code) << res->body;
  if (!mention.empty()) {
    EXPECT_NE(body["error"]["message"].get<std::string>().find(mention), std::string::npos) << res->body;
  }
}

std::vector<std::string> names(const json& tests) {
  std::vector<std::string> out;
  for (const auto& t : tests) out.push_back(t["test"]);
  return out;
}

const json* find_test(const json& tests, const std::string& name) {
  for (const auto& t : tests)
    if (t["test"] == name) return &t;
  return nullptr;
}

// Four cycles over five tests with known figures:
//   steady    passes every run, 1 s
//   breaks    passes, fails in b2, passes, passes (2 flips), 4 s
//   flaky     passes, passes with a rerun that failed (flaky) in b3, fails in b4, 2 s
//   skipper   skipped in every cycle (never ran)
//   dir/sub/t::case[x]  a name with '/' and brackets: fails in b1 only, 0.5 s then 0.7 s
void record_history(httplib::Client& cli, const std::string& project) {
  const std::string slashed = "dir/sub/t::case[x]";
  ASSERT_EQ(post_cycle(cli, project, "b1",
                       {result("steady", "passed", 1), result("breaks", "passed", 4), result("flaky", "passed", 2),
                        result("skipper", "skipped", 0), result(slashed, "failed", 0.5)})
                ->status,
            201);
  ASSERT_EQ(post_cycle(cli, project, "b2",
                       {result("steady", "passed", 1), result("breaks", "failed", 4), result("flaky", "passed", 2),
                        result("skipper", "skipped", 0), result(slashed, "passed", 0.7)})
                ->status,
            201);
  ASSERT_EQ(post_cycle(cli, project, "b3",
                       {result("steady", "passed", 1), result("breaks", "passed", 4),
                        result("flaky", "passed", 2, true), result("skipper", "skipped", 0)})
                ->status,
            201);
  ASSERT_EQ(post_cycle(cli, project, "b4",
                       {result("steady", "passed", 1), result("breaks", "passed", 4), result("flaky", "failed", 2),
                        result("skipper", "skipped", 0)})
                ->status,
            201);
}

}  // namespace

TEST(DaemonTestViews, ListGivesEachTestsRecordedFiguresWithNullsWhereNoValueExists) {
  Daemon daemon;
  auto cli = daemon.client();
  record_history(cli, "p");
  const json answer = get_json(cli, "/api/v1/projects/p/tests");
  EXPECT_EQ(answer["project"], "p");
  EXPECT_EQ(answer["sort"], "name");
  EXPECT_EQ(answer["total"], 5);
  ASSERT_EQ(answer["tests"].size(), 5u);
  EXPECT_EQ(names(answer["tests"]), (std::vector<std::string>{"breaks", "dir/sub/t::case[x]", "flaky", "skipper", "steady"}));
  for (const auto& t : answer["tests"]) {
    for (const char* key : {"test", "runs", "failures", "failure_rate", "flaky_runs", "flip_rate", "last_failure_cycle",
                            "runs_since_failure", "expected_duration", "last_seen_cycle"}) {
      EXPECT_TRUE(t.contains(key)) << key << " in " << t.dump();
    }
  }

  const json& breaks = *find_test(answer["tests"], "breaks");
  EXPECT_EQ(breaks["runs"], 4);
  EXPECT_EQ(breaks["failures"], 1);
  EXPECT_DOUBLE_EQ(breaks["failure_rate"].get<double>(), 0.25);
  EXPECT_EQ(breaks["flaky_runs"], 0);
  EXPECT_DOUBLE_EQ(breaks["flip_rate"].get<double>(), 2.0 / 3.0);
  EXPECT_EQ(breaks["last_failure_cycle"], "b2");
  EXPECT_EQ(breaks["runs_since_failure"], 2);
  EXPECT_DOUBLE_EQ(breaks["expected_duration"].get<double>(), 4.0);
  EXPECT_EQ(breaks["last_seen_cycle"], "b4");

  const json& steady = *find_test(answer["tests"], "steady");
  EXPECT_EQ(steady["runs"], 4);
  EXPECT_EQ(steady["failures"], 0);
  EXPECT_DOUBLE_EQ(steady["failure_rate"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(steady["flip_rate"].get<double>(), 0.0);
  EXPECT_TRUE(steady["last_failure_cycle"].is_null());
  EXPECT_TRUE(steady["runs_since_failure"].is_null());

  const json& flaky = *find_test(answer["tests"], "flaky");
  EXPECT_EQ(flaky["flaky_runs"], 1);
  EXPECT_EQ(flaky["failures"], 1);
  EXPECT_EQ(flaky["last_failure_cycle"], "b4");
  EXPECT_EQ(flaky["runs_since_failure"], 0);  // the last run failed

  // Only ever skipped: it exists, but has no rate, no duration and no flip rate yet.
  const json& skipper = *find_test(answer["tests"], "skipper");
  EXPECT_EQ(skipper["runs"], 0);
  EXPECT_EQ(skipper["failures"], 0);
  EXPECT_TRUE(skipper["failure_rate"].is_null());
  EXPECT_TRUE(skipper["flip_rate"].is_null());
  EXPECT_TRUE(skipper["expected_duration"].is_null());
  EXPECT_TRUE(skipper["last_failure_cycle"].is_null());
  EXPECT_EQ(skipper["last_seen_cycle"], "b4");

  // Ran twice: a flip rate over one opportunity; last seen in b2, not in the newest cycle.
  const json& slashed = *find_test(answer["tests"], "dir/sub/t::case[x]");
  EXPECT_EQ(slashed["runs"], 2);
  EXPECT_DOUBLE_EQ(slashed["flip_rate"].get<double>(), 1.0);
  EXPECT_EQ(slashed["last_failure_cycle"], "b1");
  EXPECT_EQ(slashed["runs_since_failure"], 1);
  EXPECT_DOUBLE_EQ(slashed["expected_duration"].get<double>(), 0.6);  // median of 0.5 and 0.7
  EXPECT_EQ(slashed["last_seen_cycle"], "b2");
}

TEST(DaemonTestViews, EverySortOrderAndTheLimit) {
  Daemon daemon;
  auto cli = daemon.client();
  record_history(cli, "p");
  using V = std::vector<std::string>;
  const std::string base = "/api/v1/projects/p/tests?sort=";
  // failure_rate: 0.5 (slashed), 0.25 (breaks, flaky: ties by name), 0 (steady), never ran last.
  EXPECT_EQ(names(get_json(cli, base + "failure_rate")["tests"]),
            (V{"dir/sub/t::case[x]", "breaks", "flaky", "steady", "skipper"}));
  EXPECT_EQ(names(get_json(cli, base + "flaky")["tests"]),
            (V{"flaky", "skipper", "dir/sub/t::case[x]", "breaks", "steady"}));
  EXPECT_EQ(names(get_json(cli, base + "duration")["tests"]),
            (V{"breaks", "flaky", "steady", "dir/sub/t::case[x]", "skipper"}));
  // recent: latest failure first (b4, b2, b1), never failed last by name.
  EXPECT_EQ(names(get_json(cli, base + "recent")["tests"]),
            (V{"flaky", "breaks", "dir/sub/t::case[x]", "skipper", "steady"}));
  EXPECT_EQ(get_json(cli, base + "recent")["sort"], "recent");

  const json limited = get_json(cli, base + "duration&limit=2");
  EXPECT_EQ(names(limited["tests"]), (V{"breaks", "flaky"}));
  EXPECT_EQ(limited["total"], 5);
  EXPECT_EQ(get_json(cli, "/api/v1/projects/p/tests?limit=1000000")["tests"].size(), 5u);
  // The same question answers the same twice.
  EXPECT_EQ(get_json(cli, base + "flaky"), get_json(cli, base + "flaky"));
}

TEST(DaemonTestViews, DefaultLimitIsOneHundred) {
  Daemon daemon;
  auto cli = daemon.client();
  json results = json::array();
  for (int i = 0; i < 150; ++i) results.push_back(result(std::string("t").append(std::to_string(1000 + i)), "passed", 1));
  ASSERT_EQ(post_cycle(cli, "p", "c1", results)->status, 201);
  const json answer = get_json(cli, "/api/v1/projects/p/tests");
  EXPECT_EQ(answer["total"], 150);
  ASSERT_EQ(answer["tests"].size(), 100u);
  EXPECT_EQ(answer["tests"][0]["test"], "t1000");
  EXPECT_EQ(answer["tests"][99]["test"], "t1099");
}

TEST(DaemonTestViews, OneTestWithItsResultsFoundRawOrPercentEncoded) {
  Daemon daemon;
  auto cli = daemon.client();
  record_history(cli, "p");
  const json raw = get_json(cli, "/api/v1/projects/p/tests/dir/sub/t::case[x]");
  const json encoded = get_json(cli, "/api/v1/projects/p/tests/dir%2Fsub%2Ft%3A%3Acase%5Bx%5D");
  EXPECT_EQ(raw, encoded);
  EXPECT_EQ(raw["project"], "p");
  EXPECT_EQ(raw["test"], "dir/sub/t::case[x]");
  EXPECT_EQ(raw["runs"], 2);
  EXPECT_EQ(raw["last_failure_cycle"], "b1");
  ASSERT_EQ(raw["results"].size(), 2u);
  EXPECT_EQ(raw["results"][0], (json{{"cycle", "b1"}, {"verdict", "failed"}, {"duration", 0.5}, {"flaky", false}, {"runs", 1}}));
  EXPECT_EQ(raw["results"][1], (json{{"cycle", "b2"}, {"verdict", "passed"}, {"duration", 0.7}, {"flaky", false}, {"runs", 1}}));

  const json flaky = get_json(cli, "/api/v1/projects/p/tests/flaky");
  ASSERT_EQ(flaky["results"].size(), 4u);
  EXPECT_EQ(flaky["results"][2]["flaky"], true);
  EXPECT_EQ(flaky["results"][2]["cycle"], "b3");
  EXPECT_EQ(flaky["results"][3]["verdict"], "failed");
  // Skipped results are results too.
  const json skipper = get_json(cli, "/api/v1/projects/p/tests/skipper");
  ASSERT_EQ(skipper["results"].size(), 4u);
  EXPECT_EQ(skipper["results"][0]["verdict"], "skipped");

  // Spaces and non-ASCII names, percent-encoded.
  ASSERT_EQ(post_cycle(cli, "p", "b5", {result("a test ä", "passed", 1)})->status, 201);
  EXPECT_EQ(get_json(cli, "/api/v1/projects/p/tests/a%20test%20%C3%A4")["test"], "a test ä");
}

TEST(DaemonTestViews, OneTestGivesItsNewestHundredResultsOldestFirst) {
  Daemon daemon;
  auto cli = daemon.client();
  cli.set_keep_alive(true);
  for (int c = 1; c <= 103; ++c) {
    // "rare" runs in every other cycle only, "every" in all of them.
    json results = json::array({result("every", c % 10 == 0 ? "failed" : "passed", 1)});
    if (c % 2 == 0) results.push_back(result("rare", "passed", 2));
    ASSERT_EQ(post_cycle(cli, "p", std::string("c").append(std::to_string(c)), results)->status, 201);
  }
  const json every = get_json(cli, "/api/v1/projects/p/tests/every");
  ASSERT_EQ(every["results"].size(), 100u);
  EXPECT_EQ(every["results"][0]["cycle"], "c4");
  EXPECT_EQ(every["results"][99]["cycle"], "c103");
  EXPECT_EQ(every["runs"], 103);
  EXPECT_EQ(every["failures"], 10);
  EXPECT_EQ(every["last_failure_cycle"], "c100");
  EXPECT_EQ(every["runs_since_failure"], 3);
  const json rare = get_json(cli, "/api/v1/projects/p/tests/rare");
  ASSERT_EQ(rare["results"].size(), 51u);
  EXPECT_EQ(rare["results"][0]["cycle"], "c2");
  EXPECT_EQ(rare["results"][50]["cycle"], "c102");
  EXPECT_EQ(rare["last_seen_cycle"], "c102");
}

TEST(DaemonTestViews, UnknownProjectOrTestIs404) {
  Daemon daemon;
  auto cli = daemon.client();
  expect_error(cli.Get("/api/v1/projects/nope/tests"), 404, "project_not_found", "nope");
  expect_error(cli.Get("/api/v1/projects/nope/tests/a"), 404, "project_not_found", "nope");
  ASSERT_EQ(post_cycle(cli, "p", "c1", {result("a", "passed", 1)})->status, 201);
  expect_error(cli.Get("/api/v1/projects/p/tests/b"), 404, "test_not_found", "'b'");
  expect_error(cli.Get("/api/v1/projects/p/tests/a%2Fb"), 404, "test_not_found", "'a/b'");
  expect_error(cli.Get("/api/v1/projects/p/tests/"), 404, "not_found");
  expect_error(cli.Get("/api/v1/projects/bad%20name/tests"), 400, "invalid_project");
  expect_error(cli.Post("/api/v1/projects/p/tests", "{}", "application/json"), 405, "method_not_allowed");
  expect_error(cli.Delete("/api/v1/projects/p/tests/a"), 405, "method_not_allowed");
}

TEST(DaemonTestViews, BadSortOrLimitIs400NamingTheParameter) {
  Daemon daemon;
  auto cli = daemon.client();
  ASSERT_EQ(post_cycle(cli, "p", "c1", {result("a", "passed", 1)})->status, 201);
  for (const std::string sort : {"x", "NAME", "", "failure-rate"}) {
    expect_error(cli.Get("/api/v1/projects/p/tests?sort=" + sort), 400, "invalid_request", "sort");
  }
  for (const std::string limit : {"0", "-1", "x", "1000001", "1.5", "", "%201"}) {
    expect_error(cli.Get("/api/v1/projects/p/tests?limit=" + limit), 400, "invalid_request", "limit");
  }
  expect_error(cli.Get("/api/v1/projects/p/tests?limit=1&limit=2"), 400, "invalid_request", "limit");
  // An unknown project with a bad parameter: the parameter is refused first, like prioritize's.
  expect_error(cli.Get("/api/v1/projects/nope/tests?sort=x"), 400, "invalid_request", "sort");
  // Invalid UTF-8 in a test id.
  expect_error(cli.Get("/api/v1/projects/p/tests/%FF"), 400, "invalid_request", "test");
}

TEST(DaemonTestViews, NeedTheTokenLikeEveryApiRoute) {
  Daemon daemon(DaemonOptions::with_env({{"QPRIO_TOKEN", "tok"}}));
  auto anonymous = daemon.client();
  auto authed = daemon.client("tok");
  ASSERT_EQ(post_cycle(authed, "p", "c1", {result("a", "passed", 1)})->status, 201);
  expect_error(anonymous.Get("/api/v1/projects/p/tests"), 401, "unauthorized");
  expect_error(anonymous.Get("/api/v1/projects/p/tests/a"), 401, "unauthorized");
  expect_error(daemon.client("wrong").Get("/api/v1/projects/p/tests"), 401, "unauthorized");
  EXPECT_EQ(get_json(authed, "/api/v1/projects/p/tests")["tests"].size(), 1u);
  EXPECT_EQ(get_json(authed, "/api/v1/projects/p/tests/a")["results"].size(), 1u);
}
