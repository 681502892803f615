// The daemon's shadow baseline and time to first failure: every evaluated cycle is also scored with the
// latest_failure rule's order from the same history, in the POST answer, the evaluation rows and the
// project summary; and a young project's repeat failures lead the next order.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <set>
#include <string>
#include <vector>

#include "tests/support/api_calls.h"
#include "tests/support/daemon.h"

using nlohmann::json;
using qprio::testing::Daemon;
using qprio::testing::ok_body;
using qprio::testing::post;

namespace {

json result(const std::string& test, const std::string& verdict, double duration) {
  return {{"test", test}, {"verdict", verdict}, {"duration", duration}};
}

}  // namespace

TEST(DaemonShadowBaseline, PostAnswerScoresTheLatestFailureOrderFromTheHistoryBeforeTheCycle) {
  Daemon daemon;
  auto cli = daemon.client();
  // Cycle 1: only b fails.
  ok_body(post(cli, "/api/v1/projects/p/cycles",
               {{"cycle", "1"},
                {"results", {result("a", "passed", 1.0), result("b", "failed", 2.0), result("c", "passed", 0.5)}}}),
          201);
  // Cycle 2: b and c fail. From the history before it, latest_failure runs b (failed in its last run),
  // then the never-failed tests shorter first: c (0.5 s), a (1 s).
  const json answer = ok_body(
      post(cli, "/api/v1/projects/p/cycles",
           {{"cycle", "2"},
            {"results", {result("a", "passed", 1.0), result("b", "failed", 2.0), result("c", "failed", 0.5)}}}),
      201);
  const json& evaluation = answer.at("evaluation");
  const json& baseline = evaluation.at("baseline");
  EXPECT_EQ(baseline.at("name"), "latest_failure");
  // Order b, c, a with durations 2, 0.5, 1 and failures at positions 1 and 2 (n = 3, m = 2, total 3.5 s):
  // APFD = 1 - (1 + 2) / 6 + 1 / 6; APFDc = ((3.5 - 1) + (1.5 - 0.25)) / (3.5 * 2).
  EXPECT_NEAR(baseline.at("apfd").get<double>(), 1.0 - 3.0 / 6.0 + 1.0 / 6.0, 1e-12);
  EXPECT_NEAR(baseline.at("apfdc").get<double>(), 3.75 / 7.0, 1e-12);
  EXPECT_NEAR(baseline.at("first_failure_seconds").get<double>(), 2.0, 1e-12);
  EXPECT_TRUE(baseline.at("nrpa").is_number());
  // qprio's own figure is there too, measured the same way.
  EXPECT_TRUE(evaluation.at("apfdc").is_number());
  ASSERT_TRUE(evaluation.at("first_failure_seconds").is_number());
  EXPECT_GE(evaluation.at("first_failure_seconds").get<double>(), 0.5);
  EXPECT_LE(evaluation.at("first_failure_seconds").get<double>(), 3.5);
}

TEST(DaemonShadowBaseline, ServedOrdersFirstFailureTimeIsMeasuredOnTheOrderTheJobRan) {
  Daemon daemon;
  auto cli = daemon.client();
  ok_body(post(cli, "/api/v1/projects/p/cycles",
               {{"cycle", "1"},
                {"results", {result("a", "passed", 1.0), result("b", "failed", 3.0), result("c", "passed", 0.25)}}}),
          201);
  const json served =
      ok_body(post(cli, "/api/v1/projects/p/prioritize", {{"tests", {"a", "b", "c"}}, {"cycle", "2"}}), 200);
  const std::vector<std::string> order = served.at("order").get<std::vector<std::string>>();
  ASSERT_EQ(order.size(), 3u);
  const json answer = ok_body(
      post(cli, "/api/v1/projects/p/cycles",
           {{"cycle", "2"},
            {"results", {result("a", "failed", 1.0), result("b", "passed", 3.0), result("c", "passed", 0.25)}}}),
      201);
  double expected = 0.0;
  for (const auto& t : order) {
    expected += t == "a" ? 1.0 : t == "b" ? 3.0 : 0.25;
    if (t == "a") break;
  }
  EXPECT_EQ(answer.at("evaluation").at("source"), "served");
  EXPECT_NEAR(answer.at("evaluation").at("first_failure_seconds").get<double>(), expected, 1e-12);
  // The baseline runs b (failed last) first, then c, then a: a is found after 4.25 s.
  EXPECT_NEAR(answer.at("evaluation").at("baseline").at("first_failure_seconds").get<double>(), 4.25, 1e-12);
}

TEST(DaemonShadowBaseline, EvaluationRowsAndSummaryCarryTheBaseline) {
  Daemon daemon;
  auto cli = daemon.client();
  ok_body(post(cli, "/api/v1/projects/p/cycles",
               {{"cycle", "1"}, {"results", {result("a", "failed", 1.0), result("b", "passed", 1.0)}}}),
          201);
  ok_body(post(cli, "/api/v1/projects/p/cycles",
               {{"cycle", "2"}, {"results", {result("a", "passed", 1.0), result("b", "passed", 1.0)}}}),
          201);
  const json rows = ok_body(cli.Get("/api/v1/projects/p/evaluation"), 200).at("cycles");
  ASSERT_EQ(rows.size(), 2u);
  for (const char* field : {"baseline_apfd", "baseline_apfdc", "baseline_nrpa", "first_failure_seconds",
                            "baseline_first_failure_seconds", "apfd", "apfdc", "nrpa"}) {
    EXPECT_TRUE(rows[0].contains(field)) << field;
    EXPECT_TRUE(rows[1].contains(field)) << field;
  }
  EXPECT_EQ(rows[0].at("baseline"), "latest_failure");
  // A cycle whose only test failed: one position, so every order is the same.
  EXPECT_NEAR(rows[0].at("first_failure_seconds").get<double>(), rows[0].at("baseline_first_failure_seconds").get<double>(),
              1e-12);
  // Without failures APFD, APFDc and the first-failure times are null; NRPA is still defined.
  EXPECT_TRUE(rows[1].at("baseline_apfdc").is_null());
  EXPECT_TRUE(rows[1].at("first_failure_seconds").is_null());
  EXPECT_TRUE(rows[1].at("baseline_first_failure_seconds").is_null());
  EXPECT_TRUE(rows[1].at("baseline_nrpa").is_number());

  const json summary = ok_body(cli.Get("/api/v1/projects/p"), 200).at("evaluation");
  for (const char* field : {"mean_baseline_apfd", "mean_baseline_apfdc", "mean_baseline_nrpa"}) {
    ASSERT_TRUE(summary.contains(field)) << field;
  }
  EXPECT_NEAR(summary.at("mean_baseline_apfdc").get<double>(), rows[0].at("baseline_apfdc").get<double>(), 1e-12);
  EXPECT_NEAR(summary.at("mean_baseline_nrpa").get<double>(),
              (rows[0].at("baseline_nrpa").get<double>() + rows[1].at("baseline_nrpa").get<double>()) / 2.0, 1e-12);
}

TEST(DaemonShadowBaseline, YoungProjectsRepeatFailuresAreExactlyTheTopOfTheOrder) {
  // 20 tests named the way different runners name them, durations from 0 to 5 s; the same 8 fail
  // (some as errors) in each of three cycles. The passing ones include the shortest tests.
  const std::vector<std::string> names = {
      "MathTest.Add",        "MathTest.Div",          "tests/test_io.py::test_read[a b]", "tests/test_io.py::test_write",
      "com.acme.FooTest.bar", "com.acme.FooTest.baz", "src/app.test.js",                  "Suite/Param.Run/0",
      "Suite/Param.Run/1",    "pkg.TestServe",        "pkg.TestClose",                    "db.migrate",
      "db.rollback",          "ui.render",            "ui.click",                         "net.retry",
      "net.timeout",          "cache.hit",            "cache.miss",                       "log.rotate"};
  const std::set<std::string> failing = {"MathTest.Div", "tests/test_io.py::test_write", "com.acme.FooTest.baz",
                                         "Suite/Param.Run/1", "pkg.TestClose", "db.rollback", "net.timeout",
                                         "log.rotate"};
  auto duration_of = [&](std::size_t i) { return i == 0 ? 0.001 : static_cast<double>(i % 6) * 1.0 - (i % 2) * 0.5 + 0.5; };
  Daemon daemon;
  auto cli = daemon.client();
  for (int c = 1; c <= 3; ++c) {
    json results = json::array();
    for (std::size_t i = 0; i < names.size(); ++i) {
      const bool fails = failing.count(names[i]) != 0;
      const double d = std::clamp(duration_of(i), 0.0, 5.0);
      results.push_back(result(names[i], fails ? (i == 10 ? "error" : "failed") : "passed", d));
    }
    ok_body(post(cli, "/api/v1/projects/young/cycles", {{"cycle", std::to_string(c)}, {"results", results}}), 201);
  }
  const json order_answer = ok_body(cli.Get("/api/v1/projects/young/prioritize"), 200);
  const auto order = order_answer.at("order").get<std::vector<std::string>>();
  ASSERT_EQ(order.size(), names.size());
  const std::set<std::string> top(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(failing.size()));
  EXPECT_EQ(top, failing) << order_answer.dump();
}
