// Scoring what ran, through a real qpriod on both backends: a cycle's executed_order is the order its
// evaluation scores ("source": "executed"), stored and answered by GET cycle, part of the cycle's content
// (200 on the same retry, 409 saying what differs otherwise), refused with a 400 naming the entry when
// it repeats a test, names none of the results or is no string; the 409 detail of every field a retry
// can change; tests recorded only as skipped are known, not new, and rank last; a collection error's
// file id hands its failure to the file's tests and stops leading once the file imports again.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <string>
#include <vector>

#include "tests/support/api_calls.h"
#include "tests/support/daemon.h"

using nlohmann::json;
using qprio::testing::Daemon;
using qprio::testing::DaemonBackendTest;
using qprio::testing::ok_body;
using qprio::testing::post;

namespace {

// Names built by appending: "literal" + std::string trips GCC 12's false -Wrestrict.
std::string cat(std::string a, const std::string& b) { return a.append(b); }

// The error message of a refusal with `status`.
std::string refusal(const httplib::Result& res, int status) {
  const json body = ok_body(res, status);
  return body.contains("error") ? body["error"].value("message", "") : "";
}

std::string path_of(const std::string& project, const std::string& rest) {
  return cat(cat("/api/v1/projects/", project), rest);
}

std::vector<std::string> suite(int n) {
  std::vector<std::string> tests;
  for (int i = 0; i < n; ++i) tests.push_back(cat("t", std::to_string(i)));
  return tests;
}

json results_of(const std::vector<std::string>& tests, const std::string& failing, double duration = 1.0) {
  json results = json::array();
  for (const auto& t : tests)
    results.push_back({{"test", t}, {"verdict", t == failing ? "failed" : "passed"}, {"duration", duration}});
  return results;
}

// APFD of an order of n equally long tests with one failure at 1-based position p: 1 - p/n + 1/(2n).
double apfd_one_failure(double p, double n) { return 1.0 - p / n + 1.0 / (2.0 * n); }

class ExecutedOrderDaemon : public DaemonBackendTest {};
INSTANTIATE_DAEMON_BACKENDS(ExecutedOrderDaemon);

TEST_P(ExecutedOrderDaemon, AFailingTestRunFourthWhileServedSeventhIsScoredFourth) {
  Daemon daemon(options());
  auto cli = daemon.client();
  const auto tests = suite(10);
  // Two cycles of history, so the served order is the model's and not the caller's.
  for (int k = 0; k < 2; ++k) {
    ok_body(post(cli, path_of("p", "/cycles"), {{"cycle", cat("h", std::to_string(k))}, {"results", results_of(tests, "t9")}}),
            201);
  }
  const json served = ok_body(post(cli, path_of("p", "/prioritize"), {{"tests", tests}, {"cycle", "c1"}}), 200);
  const std::vector<std::string> order = served.at("order").get<std::vector<std::string>>();
  ASSERT_EQ(order.size(), 10u);
  // The runner (grouping by module, say) ran the served 7th test 4th; it reports the first four only:
  // the others follow in the served order.
  const std::string failing = order[6];
  const json executed = json::array({order[0], order[1], order[2], failing});
  const json body = {{"cycle", "c1"}, {"results", results_of(tests, failing)}, {"executed_order", executed}};
  const json answer = ok_body(post(cli, path_of("p", "/cycles"), body), 201);
  const json& evaluation = answer.at("evaluation");
  EXPECT_EQ(evaluation.at("source"), "executed");
  EXPECT_NEAR(evaluation.at("apfd").get<double>(), apfd_one_failure(4, 10), 1e-12);
  EXPECT_NEAR(evaluation.at("first_failure_seconds").get<double>(), 4.0, 1e-12);
  // The served order would have scored it 7th.
  EXPECT_GT(evaluation.at("apfd").get<double>(), apfd_one_failure(7, 10) + 0.2);

  const json cycle = ok_body(cli.Get(path_of("p", "/cycles/c1")), 200);
  EXPECT_EQ(cycle.at("executed_order"), executed);
  // The evaluation rows read the executed order's scores too.
  const json rows = ok_body(cli.Get(path_of("p", "/evaluation")), 200);
  bool found = false;
  for (const json& row : rows.at("cycles")) {
    if (row.at("cycle") != "c1") continue;
    found = true;
    EXPECT_EQ(row.at("source"), "executed");
  }
  EXPECT_TRUE(found) << rows.dump();

  // The same POST again is a retry; the same results without the order, a conflict that says so.
  EXPECT_EQ(ok_body(post(cli, path_of("p", "/cycles"), body), 200), answer);
  const std::string message =
      refusal(post(cli, path_of("p", "/cycles"), {{"cycle", "c1"}, {"results", results_of(tests, failing)}}), 409);
  EXPECT_NE(message.find("executed_order differs"), std::string::npos) << message;

  // Without an executed order, a cycle hashes and scores as before: served.
  const json plain = ok_body(post(cli, path_of("p", "/cycles"), {{"cycle", "c2"}, {"results", results_of(tests, "t9")}}), 201);
  EXPECT_EQ(plain.at("evaluation").at("source"), "model");
  EXPECT_EQ(ok_body(cli.Get(path_of("p", "/cycles/c2")), 200).at("executed_order"), json::array());
}

TEST_P(ExecutedOrderDaemon, AnExecutedOrderThatRepeatsATestIs400NamingTheEntryAndStoresNothing) {
  Daemon daemon(options());
  auto cli = daemon.client();
  const auto tests = suite(5);
  const auto refuse = [&](const json& executed, const std::string& expected) {
    SCOPED_TRACE(executed.dump());
    const std::string message = refusal(
        post(cli, path_of("p", "/cycles"), {{"cycle", "c1"}, {"results", results_of(tests, "t1")}, {"executed_order", executed}}),
        400);
    EXPECT_NE(message.find(expected), std::string::npos) << message;
  };
  refuse(json::array({"t0", "t1", "t2", "t1"}), "executed_order[3] repeats a test");
  refuse(json::array({"t0", "t1", "t2", "t7"}), "executed_order[3] is not the test of any of the results");
  refuse(json::array({"t0", "t1", "t2", 3}), "executed_order[3] must be a string");
  refuse(json("t0"), "executed_order must be an array");
  refuse(json::array({"t0", "t1", "t2", "t3", "t4", "t0"}), "executed_order[5] repeats a test");
  // Nothing was written: no project exists.
  EXPECT_EQ(cli.Get(path_of("p", "/cycles/c1"))->status, 404);
  // A body the fast path reads (members in any order) is checked the same way.
  const std::string text = cat(cat(R"({"executed_order":["t0","t0"],"cycle":"c1","results":)", results_of(tests, "t1").dump()), "}");
  const auto res = cli.Post(path_of("p", "/cycles"), text, "application/json");
  EXPECT_NE(refusal(res, 400).find("executed_order[1] repeats a test"), std::string::npos);
}

TEST_P(ExecutedOrderDaemon, AConflictSaysWhatDiffers) {
  Daemon daemon(options());
  auto cli = daemon.client();
  const auto tests = suite(6);
  const json first = {{"cycle", "c1"},
                      {"results", results_of(tests, "t1")},
                      {"revision", "abc"},
                      {"changed_files", json::array({"src/a.py"})},
                      {"executed_order", json::array({"t1", "t0"})}};
  ok_body(post(cli, path_of("p", "/cycles"), first), 201);
  const auto conflict = [&](const json& retry) { return refusal(post(cli, path_of("p", "/cycles"), retry), 409); };

  json durations = first;
  for (int k = 0; k < 3; ++k) durations["results"][k]["duration"] = 2.5;
  EXPECT_NE(conflict(durations).find("durations of 3 tests differ, verdicts equal"), std::string::npos) << conflict(durations);

  json verdicts = first;
  verdicts["results"] = results_of(tests, "t2");
  EXPECT_NE(conflict(verdicts).find("verdicts of 2 tests differ"), std::string::npos) << conflict(verdicts);

  json membership = first;
  membership["results"] = results_of({"t0", "t1", "t2", "t3", "t4", "x1", "x2"}, "t1");  // t5 missing
  EXPECT_NE(conflict(membership).find("tests differ: 2 added, 1 missing"), std::string::npos) << conflict(membership);

  json revision = first;
  revision["revision"] = "abd";
  EXPECT_NE(conflict(revision).find("revision differs"), std::string::npos) << conflict(revision);

  json files = first;
  files["changed_files"] = json::array({"src/b.py"});
  EXPECT_NE(conflict(files).find("changed_files differ"), std::string::npos) << conflict(files);

  json executed = first;
  executed["executed_order"] = json::array({"t0", "t1"});
  const std::string only_order = conflict(executed);
  EXPECT_NE(only_order.find("executed_order differs"), std::string::npos) << only_order;
  EXPECT_EQ(only_order.find("tests differ"), std::string::npos) << only_order;
  EXPECT_NE(only_order.find("recorded with different results"), std::string::npos) << only_order;

  // Unchanged: a retry, 200.
  ok_body(post(cli, path_of("p", "/cycles"), first), 200);
}

TEST_P(ExecutedOrderDaemon, ATestRecordedOnlyAsSkippedIsKnownAndRanksAfterTheTestsThatRun) {
  Daemon daemon(options());
  auto cli = daemon.client();
  const auto tests = suite(4);
  for (int k = 0; k < 3; ++k) {
    json results = results_of(tests, k == 1 ? "t2" : "");
    results.push_back({{"test", "skip_marked"}, {"verdict", "skipped"}, {"duration", 0.0}});
    ok_body(post(cli, path_of("p", "/cycles"), {{"cycle", cat("c", std::to_string(k))}, {"results", results}}), 201);
  }
  json ask = {{"tests", {"skip_marked", "t0", "t1", "t2", "t3", "brand_new"}}};
  const json answer = ok_body(post(cli, path_of("p", "/prioritize"), ask), 200);
  EXPECT_EQ(answer.at("new_tests"), json::array({"brand_new"}));
  EXPECT_EQ(answer.at("unknown_tests"), 1);
  EXPECT_EQ(answer.at("order").back(), "skip_marked") << answer.dump();
  // The ranking without a list (the recent tests, as the dashboard's next order reads it) too.
  const json recent = ok_body(cli.Get(path_of("p", "/prioritize")), 200);
  EXPECT_EQ(recent.at("order").back(), "skip_marked") << recent.dump();
  EXPECT_EQ(recent.at("new_tests"), json::array());
}

TEST_P(ExecutedOrderDaemon, ACollectionErrorHandsItsFailureToTheFilesTestsAndStopsLeadingOnceTheFileImports) {
  Daemon daemon(options());
  auto cli = daemon.client();
  const std::string broken = "tests/test_broken.py";
  const std::vector<std::string> broken_tests = {cat(broken, "::test_a"), cat(broken, "::test_b")};
  std::vector<std::string> ok_tests;
  for (int i = 0; i < 6; ++i) ok_tests.push_back(cat("tests/test_ok.py::test_", std::to_string(i)));
  const auto result = [](const std::string& test, const char* verdict, const std::string& file) {
    return json{{"test", test}, {"verdict", verdict}, {"duration", 1.0}, {"file", file}};
  };
  const auto cycle = [&](const std::string& id, bool imports) {
    json results = json::array();
    for (const auto& t : ok_tests) results.push_back(result(t, "passed", "tests/test_ok.py"));
    if (imports) {
      for (const auto& t : broken_tests) results.push_back(result(t, "passed", broken));
    } else {
      results.push_back(result(broken, "error", broken));  // the module failed to import
    }
    return ok_body(post(cli, path_of("p", "/cycles"), {{"cycle", id}, {"results", results}}), 201);
  };
  cycle("c0", true);
  cycle("c1", true);
  const json failing = cycle("c2", false);
  // The file's two known tests took over its failure: recorded as errored in that cycle.
  EXPECT_EQ(failing.at("tests"), 9);
  EXPECT_EQ(failing.at("failures"), 3);
  const json recorded = ok_body(cli.Get(path_of("p", "/cycles/c2")), 200);
  std::size_t taken_over = 0;
  for (const json& r : recorded.at("results")) {
    const std::string name = r.at("test");
    if (name.rfind(cat(broken, "::"), 0) == 0) {
      EXPECT_EQ(r.at("verdict"), "error");
      ++taken_over;
    }
  }
  EXPECT_EQ(taken_over, 2u);
  // "Goes first next time" holds for the file's tests, whatever the runner collects.
  std::vector<std::string> next_run = ok_tests;
  next_run.insert(next_run.end(), broken_tests.begin(), broken_tests.end());
  const json next = ok_body(post(cli, path_of("p", "/prioritize"), {{"tests", next_run}}), 200);
  const std::vector<std::string> first_two = {next.at("order").at(0), next.at("order").at(1)};
  EXPECT_TRUE(std::is_permutation(first_two.begin(), first_two.end(), broken_tests.begin())) << next.dump();

  // The file imports again: its id is no longer collected and stops leading the recent tests' order.
  cycle("c3", true);
  const json recent = ok_body(cli.Get(path_of("p", "/prioritize")), 200);
  const auto& order = recent.at("order");
  ASSERT_TRUE(std::find(order.begin(), order.end(), json(broken)) != order.end()) << recent.dump();
  EXPECT_EQ(order.back(), broken) << recent.dump();
  // The dashboard's next order reads the same ranking.
  const json dashboard_next = ok_body(cli.Get(path_of("p", "/next")), 200);
  EXPECT_NE(dashboard_next.dump().find(broken), std::string::npos);
  // A retry of the failing cycle is still a retry, and a changed one says what differs without
  // counting the taken-over tests as missing.
  json retry = {{"cycle", "c2"}, {"results", json::array()}};
  for (const auto& t : ok_tests) retry["results"].push_back(result(t, "passed", "tests/test_ok.py"));
  retry["results"].push_back(result(broken, "error", broken));
  ok_body(post(cli, path_of("p", "/cycles"), retry), 200);
  retry["results"][0]["duration"] = 3.0;
  const std::string message = refusal(post(cli, path_of("p", "/cycles"), retry), 409);
  EXPECT_NE(message.find("durations of 1 test differ, verdicts equal"), std::string::npos) << message;
  EXPECT_EQ(message.find("missing"), std::string::npos) << message;
}

}  // namespace
