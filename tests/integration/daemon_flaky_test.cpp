// Flaky tests through a real qpriod and the real CLI: "revision" on POST cycles (validated, part of the
// retry content), GET .../flaky with both kinds of evidence (reruns that disagreed inside a cycle, two
// cycles of one revision that disagree), a failure alone never flaky, the window, the order by rate,
// 404/400/401; `qprio record --revision` and `qprio flaky` (lines, json, server down, --strict).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/support/cli_run.h"
#include "tests/support/daemon.h"
#include "tests/support/temp_dir.h"

using nlohmann::json;
using qprio::testing::CliRun;
using qprio::testing::Daemon;
using qprio::testing::DaemonOptions;

namespace {

json result(const std::string& test, const std::string& verdict, bool flaky = false) {
  json r = {{"test", test}, {"verdict", verdict}, {"duration", 1.0}};
  if (flaky) r["flaky"] = true;
  return r;
}

httplib::Result post_cycle(httplib::Client& cli, const std::string& id, json results,
                           const std::optional<std::string>& revision = std::nullopt) {
  // `{result(...)}` with one element is an array for GCC but a copy of the element for Clang (CWG 2137).
  if (!results.is_array()) results = json::array({std::move(results)});
  json body = {{"cycle", id}, {"results", std::move(results)}};
  if (revision) body["revision"] = *revision;
  return cli.Post("/api/v1/projects/p/cycles", body.dump(), "application/json");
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

const json* find_test(const json& tests, const std::string& name) {
  for (const auto& t : tests)
    if (t["test"] == name) return &t;
  return nullptr;
}

// c1..c5:
//   rerun     marked flaky (its reruns disagreed) in c2 and c4; ran in all five
//   broken    fails in c1 (revision A), passes in c2 (no revision): one failing run is not flakiness
//   commit    fails in c1 (revision A), passes in c3 (revision A again): flaky by revision
//   steady    fails in both cycles of revision A: consistent, not flaky
//   moved     fails in c4 (revision B), passes in c5 (revision C): new code, not flaky
void record_history(httplib::Client& cli) {
  ASSERT_EQ(post_cycle(cli, "c1",
                       {result("rerun", "passed"), result("broken", "failed"), result("commit", "failed"),
                        result("steady", "failed")},
                       "A")
                ->status,
            201);
  ASSERT_EQ(post_cycle(cli, "c2", {result("rerun", "failed", true), result("broken", "passed")})->status, 201);
  ASSERT_EQ(post_cycle(cli, "c3",
                       {result("rerun", "passed"), result("commit", "passed"), result("steady", "failed")},
                       "A")
                ->status,
            201);
  ASSERT_EQ(post_cycle(cli, "c4", {result("rerun", "passed", true), result("moved", "failed")}, "B")->status, 201);
  ASSERT_EQ(post_cycle(cli, "c5", {result("rerun", "passed"), result("moved", "passed")}, "C")->status, 201);
}

}  // namespace

TEST(DaemonFlaky, BothKindsOfEvidenceAndAFailureAloneIsNotFlaky) {
  Daemon daemon;
  auto cli = daemon.client();
  record_history(cli);
  const json answer = get_json(cli, "/api/v1/projects/p/flaky");
  EXPECT_EQ(answer["project"], "p");
  EXPECT_EQ(answer["window"], 100);
  ASSERT_EQ(answer["tests"].size(), 2u) << answer.dump();
  // Ordered by rate: commit 1 of 2 runs, rerun 2 of 5.
  EXPECT_EQ(answer["tests"][0]["test"], "commit");
  EXPECT_EQ(answer["tests"][1]["test"], "rerun");

  const json& commit = *find_test(answer["tests"], "commit");
  EXPECT_EQ(commit["flaky_runs"], 1);
  EXPECT_EQ(commit["runs"], 2);
  EXPECT_DOUBLE_EQ(commit["flaky_rate"].get<double>(), 0.5);
  EXPECT_EQ(commit["last_flaky_cycle"], "c3");
  EXPECT_EQ(commit["evidence"],
            json::array({{{"cycle", "c3"}, {"reason", "revision"}, {"revision", "A"}, {"other_cycle", "c1"}}}));

  const json& rerun = *find_test(answer["tests"], "rerun");
  EXPECT_EQ(rerun["flaky_runs"], 2);
  EXPECT_EQ(rerun["runs"], 5);
  EXPECT_DOUBLE_EQ(rerun["flaky_rate"].get<double>(), 0.4);
  EXPECT_EQ(rerun["last_flaky_cycle"], "c4");
  EXPECT_EQ(rerun["evidence"], json::array({{{"cycle", "c2"}, {"reason", "reruns"}}, {{"cycle", "c4"}, {"reason", "reruns"}}}));

  for (const char* not_flaky : {"broken", "steady", "moved"}) EXPECT_EQ(find_test(answer["tests"], not_flaky), nullptr) << not_flaky;
}

TEST(DaemonFlaky, TheWindowCountsOnlyTheNewestCycles) {
  Daemon daemon;
  auto cli = daemon.client();
  record_history(cli);
  // The newest two cycles (c4, c5): rerun's c4 evidence only; commit's c3 is outside.
  const json two = get_json(cli, "/api/v1/projects/p/flaky?window=2");
  EXPECT_EQ(two["window"], 2);
  ASSERT_EQ(two["tests"].size(), 1u) << two.dump();
  EXPECT_EQ(two["tests"][0]["test"], "rerun");
  EXPECT_EQ(two["tests"][0]["flaky_runs"], 1);
  EXPECT_EQ(two["tests"][0]["runs"], 2);
  EXPECT_EQ(get_json(cli, "/api/v1/projects/p/flaky?window=1")["tests"].size(), 0u);
  EXPECT_EQ(get_json(cli, "/api/v1/projects/p/flaky?window=10000")["tests"].size(), 2u);
}

TEST(DaemonFlaky, ARevisionDisagreementIsFoundAgainstTheNewestEarlierCycleOfTheRevision) {
  Daemon daemon;
  auto cli = daemon.client();
  ASSERT_EQ(post_cycle(cli, "a1", {result("t", "passed")}, "X")->status, 201);
  ASSERT_EQ(post_cycle(cli, "a2", {result("t", "failed")}, "X")->status, 201);
  ASSERT_EQ(post_cycle(cli, "a3", {result("t", "passed")}, "X")->status, 201);
  ASSERT_EQ(post_cycle(cli, "a4", {result("t", "skipped")}, "X")->status, 201);
  const json answer = get_json(cli, "/api/v1/projects/p/flaky");
  ASSERT_EQ(answer["tests"].size(), 1u);
  const json& t = answer["tests"][0];
  EXPECT_EQ(t["flaky_runs"], 2);  // a2 (against a1) and a3 (against a2)
  EXPECT_EQ(t["runs"], 3);        // the skipped run is not a run
  EXPECT_EQ(t["evidence"][0]["other_cycle"], "a1");
  EXPECT_EQ(t["evidence"][1]["cycle"], "a3");
  EXPECT_EQ(t["evidence"][1]["other_cycle"], "a2");
}

TEST(DaemonFlaky, RevisionIsValidatedAndPartOfTheRetryContent) {
  Daemon daemon;
  auto cli = daemon.client();
  ASSERT_EQ(post_cycle(cli, "c1", {result("t", "passed")}, "abc")->status, 201);
  EXPECT_EQ(post_cycle(cli, "c1", {result("t", "passed")}, "abc")->status, 200);
  expect_error(post_cycle(cli, "c1", {result("t", "passed")}, "abd"), 409, "cycle_conflict");
  expect_error(post_cycle(cli, "c1", {result("t", "passed")}), 409, "cycle_conflict");
  // Without a revision the content is what it always was: a cycle posted without one retries as 200.
  ASSERT_EQ(post_cycle(cli, "c2", {result("t", "passed")})->status, 201);
  EXPECT_EQ(post_cycle(cli, "c2", {result("t", "passed")})->status, 200);
  const json null_revision = {{"cycle", "c2"}, {"results", {result("t", "passed")}}, {"revision", nullptr}};
  EXPECT_EQ(cli.Post("/api/v1/projects/p/cycles", null_revision.dump(), "application/json")->status, 200);
  for (const json& bad : {json(""), json(std::string(257, 'r')), json(12), json::array({"a"}), json("\xff")}) {
    const json body = {{"cycle", "c9"}, {"results", {result("t", "passed")}}, {"revision", bad}};
    auto res = cli.Post("/api/v1/projects/p/cycles", body.dump(-1, ' ', false, json::error_handler_t::ignore), "application/json");
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 400) << res->body;
    if (bad.is_string() && bad.get<std::string>() == "\xff") continue;  // refused by the JSON parser itself
    EXPECT_NE(res->body.find("revision"), std::string::npos) << res->body;
  }
  EXPECT_EQ(post_cycle(cli, "c9", {result("t", "passed")}, std::string(256, 'r'))->status, 201);
  EXPECT_EQ(get_json(cli, "/api/v1/projects/p")["cycles"], 3);  // the refusals wrote nothing
}

TEST(DaemonFlaky, UnknownProjectBadWindowAndAuth) {
  Daemon daemon(DaemonOptions::with_env({{"QPRIO_TOKEN", "tok"}}));
  auto cli = daemon.client("tok");
  expect_error(cli.Get("/api/v1/projects/nope/flaky"), 404, "project_not_found", "nope");
  ASSERT_EQ(post_cycle(cli, "c1", {result("t", "passed")})->status, 201);
  EXPECT_EQ(get_json(cli, "/api/v1/projects/p/flaky")["tests"], json::array());
  for (const std::string bad : {"0", "-1", "x", "10001", "", "2.5"}) {
    expect_error(cli.Get("/api/v1/projects/p/flaky?window=" + bad), 400, "invalid_request", "window");
  }
  expect_error(daemon.client().Get("/api/v1/projects/p/flaky"), 401, "unauthorized");
  expect_error(cli.Post("/api/v1/projects/p/flaky", "{}", "application/json"), 405, "method_not_allowed");
}

TEST(FlakyCli, RecordSendsTheRevisionAndFlakyPrintsLinesOrJson) {
  Daemon daemon;
  qprio::testing::TempDir dir;
  const auto write_report = [&](const std::string& name, const std::string& verdict_xml) {
    const auto path = dir.path() / name;
    std::ofstream(path) << "<testsuite name=\"s\" tests=\"2\"><testcase classname=\"pkg\" name=\"wobbly\" time=\"1\">"
                        << verdict_xml << "</testcase><testcase classname=\"pkg\" name=\"solid\" time=\"1\"/></testsuite>";
    return path.string();
  };
  const std::string url = daemon.base_url();
  const std::string failing = write_report("one.xml", "<failure message=\"boom\"/>");
  const std::string passing = write_report("two.xml", "");
  for (const auto& [cycle, report] : {std::pair{"r1", failing}, std::pair{"r2", passing}}) {
    const CliRun run = qprio::testing::run_qprio(
        {"record", "--server", url, "--project", "p", "--cycle", cycle, "--revision", "deadbeef", report});
    ASSERT_EQ(run.exit_code, 0) << run.err;
  }
  const CliRun lines = qprio::testing::run_qprio({"flaky", "--server", url, "--project", "p"});
  ASSERT_EQ(lines.exit_code, 0) << lines.err;
  EXPECT_EQ(lines.out, "pkg.wobbly\n");
  const CliRun as_json = qprio::testing::run_qprio({"flaky", "--server", url, "--project", "p", "--format", "json", "--window", "5"});
  ASSERT_EQ(as_json.exit_code, 0) << as_json.err;
  const json answer = json::parse(as_json.out);
  EXPECT_EQ(answer["window"], 5);
  ASSERT_EQ(answer["tests"].size(), 1u);
  EXPECT_EQ(answer["tests"][0]["evidence"][0]["revision"], "deadbeef");
  EXPECT_EQ(answer["tests"][0]["evidence"][0]["other_cycle"], "r1");
  EXPECT_EQ(qprio::testing::run_qprio({"flaky", "--format", "xml"}).exit_code, 2);
  EXPECT_EQ(qprio::testing::run_qprio({"record", "--revision", std::string(257, 'x'), failing}).exit_code, 2);
}

TEST(FlakyCli, ServerDownWarnsPrintsNothingAndExitsZeroUnlessStrict) {
  std::string url;
  {
    Daemon gone;
    url = gone.base_url();
  }
  const CliRun run = qprio::testing::run_qprio({"flaky", "--server", url, "--project", "p", "--timeout", "2"});
  EXPECT_EQ(run.exit_code, 0);
  EXPECT_EQ(run.out, "");
  EXPECT_NE(run.err.find("warning"), std::string::npos) << run.err;
  const CliRun as_json = qprio::testing::run_qprio({"flaky", "--server", url, "--project", "p", "--format", "json", "--timeout", "2"});
  EXPECT_EQ(as_json.exit_code, 0);
  const json fallback = json::parse(as_json.out);
  EXPECT_EQ(fallback["tests"], json::array());
  EXPECT_EQ(fallback["fallback"], true);
  const CliRun strict = qprio::testing::run_qprio({"flaky", "--strict", "--server", url, "--project", "p", "--timeout", "2"});
  EXPECT_EQ(strict.exit_code, 1);
  EXPECT_NE(strict.err.find("error"), std::string::npos);
  const CliRun unknown = [&] {
    Daemon up;
    return qprio::testing::run_qprio({"flaky", "--server", up.base_url(), "--project", "nope"});
  }();
  EXPECT_EQ(unknown.exit_code, 0);  // a 404 is a warning too
  EXPECT_NE(unknown.err.find("nope"), std::string::npos) << unknown.err;
}
