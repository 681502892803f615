// `qprio prioritize`'s subset flags, `qprio record`'s executed order and `qprio subsets`, through the
// built CLI against a stand-in server that records what it was sent (the real daemon's side is in
// client_e2e_test.cpp and client_pytest_test.cpp): what goes into the request, that order[:selected]
// is what is printed, the one line about the subset, and every usage error by name.
#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/cli_run.h"
#include "tests/support/git_checkout.h"
#include "tests/support/paths.h"
#include "tests/support/runner_env.h"
#include "tests/support/temp_dir.h"

namespace {

namespace fs = std::filesystem;
using qprio::testing::CliRun;
using qprio::testing::TempDir;

// A server that answers every request with `answer` and keeps the last request.
class RecordingServer {
 public:
  explicit RecordingServer(std::string answer, int status = 200) : answer_(std::move(answer)), status_(status) {
    const auto handler = [this](const httplib::Request& req, httplib::Response& res) {
      {
        const std::lock_guard<std::mutex> lock(mutex_);
        body_ = req.body;
        target_ = req.target;
      }
      res.status = status_;
      res.set_content(answer_, "application/json");
    };
    server_.Post(".*", handler);
    server_.Get(".*", handler);
    port_ = server_.bind_to_any_port("127.0.0.1");
    thread_ = std::thread([this] { server_.listen_after_bind(); });
    while (!server_.is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ~RecordingServer() {
    server_.stop();
    thread_.join();
  }
  std::string url() const { return "http://127.0.0.1:" + std::to_string(port_); }
  nlohmann::json body() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return nlohmann::json::parse(body_, nullptr, false);
  }
  std::string target() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return target_;
  }

 private:
  std::string answer_;
  int status_;
  mutable std::mutex mutex_;
  std::string body_, target_;
  httplib::Server server_;
  std::thread thread_;
  int port_ = 0;
};

const std::string kTests = "a.one\nb.two\nc.three\nd.four\n";
// The new daemon's answer for a subset: the selected tests first, then the others.
const std::string kSubsetAnswer =
    R"({"order": ["c.three", "a.one", "d.four", "b.two"], "selected": 2, "model_version": 4, "unknown_tests": 0,
        "subset": {"confidence": 0.9, "cycles": 50, "share": 0.23, "expected_seconds": 2.3, "total_expected_seconds": 10}})";

CliRun prioritize(const RecordingServer& server, std::vector<std::string> args, const std::vector<std::string>& env = {},
                  const fs::path& cwd = {}) {
  std::vector<std::string> argv = {"prioritize", "--server", server.url(), "--project", "demo", "--tests-from", "-"};
  argv.insert(argv.end(), args.begin(), args.end());
  return qprio::testing::run_qprio(argv, kTests, env, cwd);
}

TEST(PrioritizeSubset, ConfidenceIsSentAndOnlyTheSelectedTestsArePrintedWithOneLine) {
  RecordingServer server(kSubsetAnswer);
  for (const char* confidence : {"90%", "0.9"}) {
    const CliRun run = prioritize(server, {"--confidence", confidence});
    ASSERT_EQ(run.exit_code, 0) << run.err;
    EXPECT_EQ(server.body()["confidence"], 0.9) << server.body().dump();
    EXPECT_EQ(run.out, "c.three\na.one\n");  // order[:selected]
    EXPECT_EQ(run.err, "qprio: confidence 90% over 50 failing cycles -> 23% of the expected time, 2 of 4 tests\n");
  }
  // The environment gives it too.
  ASSERT_EQ(prioritize(server, {}, {"QPRIO_CONFIDENCE=0.8"}).exit_code, 0);
  EXPECT_EQ(server.body()["confidence"], 0.8);
}

TEST(PrioritizeSubset, APercentTimeBudgetIsATimeShareAndFullEveryIsSent) {
  RecordingServer server(kSubsetAnswer);
  ASSERT_EQ(prioritize(server, {"--time-budget", "20%", "--full-every", "5"}).exit_code, 0);
  const nlohmann::json body = server.body();
  EXPECT_EQ(body["time_share"], 0.2) << body.dump();
  EXPECT_FALSE(body.contains("time_budget")) << body.dump();
  EXPECT_EQ(body["full_every"], 5);
  EXPECT_FALSE(body.contains("full")) << "no escape hatch was used";
  ASSERT_EQ(prioritize(server, {}, {"QPRIO_TIME_BUDGET=10m"}).exit_code, 0);
  EXPECT_EQ(server.body()["time_budget"], 600.0);
}

TEST(PrioritizeSubset, QprioFullAsksForAFullRunAndTheLineSaysWhy) {
  RecordingServer server(
      R"({"order": ["c.three", "a.one", "d.four", "b.two"], "selected": 4, "full_run": true,
          "full_run_reason": "QPRIO_FULL=1"})");
  const CliRun run = prioritize(server, {"--confidence", "90%"}, {"QPRIO_FULL=1"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(server.body()["full"], true);
  EXPECT_EQ(server.body()["full_reason"], "QPRIO_FULL=1");
  EXPECT_EQ(run.out, "c.three\na.one\nd.four\nb.two\n");
  EXPECT_EQ(run.err, "qprio: full run: QPRIO_FULL=1 (4 tests)\n");
}

TEST(PrioritizeSubset, TheCommitMessageAsksForAFullRunAndNoCheckoutIsNoFullRun) {
  RecordingServer server(kSubsetAnswer);
  TempDir repo;
  std::ofstream(repo.path() / "README") << "x\n";
  qprio::testing::git(repo.path(), {"init", "-q", "-b", "main"});
  qprio::testing::git(repo.path(), {"add", "-A"});
  qprio::testing::git(repo.path(), {"commit", "-q", "-m", "fix the cache\n\n[qprio full]"});
  ASSERT_FALSE(HasFatalFailure());
  ASSERT_EQ(prioritize(server, {"--confidence", "90%"}, {}, repo.path()).exit_code, 0);
  EXPECT_EQ(server.body()["full"], true) << server.body().dump();
  EXPECT_EQ(server.body()["full_reason"], "the commit message says [qprio full]");
  // Outside a checkout git fails: no full run and not a word about it.
  TempDir plain;
  const CliRun run = prioritize(server, {"--confidence", "90%"}, {}, plain.path());
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_FALSE(server.body().contains("full")) << server.body().dump();
  EXPECT_EQ(run.err.find("warning"), std::string::npos) << run.err;
}

TEST(PrioritizeSubset, AnAnswerWithoutSelectedRunsEverythingWithAWarning) {
  RecordingServer server(R"({"order": ["c.three", "a.one", "d.four", "b.two"], "model_version": 1})");
  const CliRun run = prioritize(server, {"--time-budget", "20%"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(run.out, "c.three\na.one\nd.four\nb.two\n");
  EXPECT_NE(run.err.find("qprio: warning: qpriod's answer has no \"selected\""), std::string::npos) << run.err;
}

TEST(PrioritizeSubset, ASelectedOfZeroStillPrintsOneTest) {
  RecordingServer server(R"({"order": ["c.three", "a.one", "d.four", "b.two"], "selected": 0})");
  const CliRun run = prioritize(server, {"--time-budget", "0"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(run.out, "c.three\n");
}

TEST(PrioritizeSubset, TheGetRequestCarriesTheSubsetAsQueryParameters) {
  RecordingServer server(kSubsetAnswer);
  const CliRun run = qprio::testing::run_qprio(
      {"prioritize", "--server", server.url(), "--project", "demo", "--confidence", "90%", "--full-every", "3"}, {},
      {"QPRIO_FULL=1"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const std::string target = server.target();
  EXPECT_NE(target.find("confidence=0.9"), std::string::npos) << target;
  EXPECT_NE(target.find("full_every=3"), std::string::npos) << target;
  EXPECT_NE(target.find("full=true"), std::string::npos) << target;
  EXPECT_NE(target.find("full_reason=QPRIO_FULL%3D1"), std::string::npos) << target;
}

TEST(PrioritizeSubset, PytestsCollectSummaryLineIsWarnedAboutAndNotSent) {
  RecordingServer server(R"({"order": ["tests/test_a.py::t1", "tests/test_a.py::t2"]})");
  const CliRun run = qprio::testing::run_qprio(
      {"prioritize", "--server", server.url(), "--project", "demo", "--id-format", "pytest", "--tests-from", "-"},
      "tests/test_a.py::t1\ntests/test_a.py::t2\n\n2 tests collected in 0.02s\n");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(server.body()["tests"], nlohmann::json::parse(R"(["tests/test_a.py::t1", "tests/test_a.py::t2"])"));
  EXPECT_EQ(run.err,
            "qprio: warning: --tests-from (standard input) line 4 (\"2 tests collected in 0.02s\") cannot be a test id "
            "of --id-format pytest: a runner's summary line, not a test; and 1 blank line (line 3); not sent\n");
}

// Each malformed value exits 2 with one line naming its flag.
void expect_usage_error(const std::vector<std::string>& args, const std::string& named,
                        const std::vector<std::string>& env = {}) {
  std::vector<std::string> argv = {"prioritize"};
  argv.insert(argv.end(), args.begin(), args.end());
  const CliRun run = qprio::testing::run_qprio(argv, {}, env);
  EXPECT_EQ(run.exit_code, 2) << run.err;
  EXPECT_NE(run.err.find(named), std::string::npos) << run.err;
  EXPECT_EQ(run.out, "");
}

TEST(PrioritizeSubsetUsage, ATimeBudgetShareOverOneHundredPercentIsAUsageError) {
  expect_usage_error({"--time-budget", "120%"}, "--time-budget");
  expect_usage_error({"--time-budget", "0%"}, "--time-budget");
  expect_usage_error({"--time-budget", "20 %"}, "--time-budget");
}

TEST(PrioritizeSubsetUsage, AConfidenceWithoutPercentOrAboveOneIsAUsageError) {
  expect_usage_error({"--confidence", "90"}, "--confidence");
  expect_usage_error({"--confidence", "1.5"}, "--confidence");
  expect_usage_error({"--confidence", "0%"}, "--confidence");
  expect_usage_error({"--confidence", "high"}, "--confidence");
  expect_usage_error({}, "--confidence", {"QPRIO_CONFIDENCE=high"});
}

TEST(PrioritizeSubsetUsage, AFullEveryThatIsNoIntegerInRangeIsAUsageError) {
  expect_usage_error({"--full-every", "-1"}, "--full-every");
  expect_usage_error({"--full-every", "100001"}, "--full-every");
  expect_usage_error({"--full-every", "five"}, "--full-every");
}

TEST(PrioritizeSubsetUsage, TimeBudgetAndConfidenceTogetherIsAUsageError) {
  expect_usage_error({"--time-budget", "10m", "--confidence", "90%"}, "--time-budget and --confidence");
}

TEST(RecordExecutedOrder, TheReportsTestcaseOrderIsSentUnlessTurnedOff) {
  RecordingServer server(R"({"tests": 3, "failures": 1, "model_version": 1})", 201);
  TempDir dir;
  const fs::path report = dir.file("report.xml");
  std::ofstream(report) << "<testsuite><testcase classname=\"S\" name=\"z\" time=\"1\"/>"
                           "<testcase classname=\"S\" name=\"a\" time=\"1\"><failure/></testcase>"
                           "<testcase classname=\"S\" name=\"z\" time=\"1\"/>"
                           "<testcase classname=\"S\" name=\"m\" time=\"1\"/></testsuite>";
  const std::vector<std::string> base = {"record", "--server", server.url(), "--project", "demo", "--cycle", "7"};
  std::vector<std::string> argv = base;
  argv.push_back(report.string());
  ASSERT_EQ(qprio::testing::run_qprio(argv).exit_code, 0);
  EXPECT_EQ(server.body()["executed_order"], nlohmann::json::parse(R"(["S.z", "S.a", "S.m"])"))
      << "each test once, where it first ran";
  argv = base;
  argv.push_back("--no-executed-order");
  argv.push_back(report.string());
  ASSERT_EQ(qprio::testing::run_qprio(argv).exit_code, 0);
  EXPECT_FALSE(server.body().contains("executed_order")) << server.body().dump();
}

TEST(SubsetsCommand, PrintsTheReportAsATableOrAsJson) {
  const std::string report = R"({"project": "demo", "cycles": 12, "requested_cycles": 20,
    "shares": [{"share": 0.2, "failing_cycles_caught": 0.75, "failures_caught": 0.5, "median_first_failure_seconds": 3,
                "time_saved": 0.8, "seconds_saved": 40}],
    "confidence": [{"confidence": 0.9, "share": 0.3, "failing_cycles_caught": 0.92, "failures_caught": 0.6,
                    "median_first_failure_seconds": 4, "time_saved": 0.7, "seconds_saved": 35}]})";
  RecordingServer server(report);
  const CliRun table = qprio::testing::run_qprio({"subsets", "--server", server.url(), "--project", "demo", "--shares",
                                                  "0.2,50%", "--cycles", "20"});
  ASSERT_EQ(table.exit_code, 0) << table.err;
  // httplib's client percent-encodes the comma; the daemon decodes query parameters.
  const std::string target = std::regex_replace(server.target(), std::regex("%2C"), ",");
  EXPECT_EQ(target, "/api/v1/projects/demo/subsets?shares=0.2,0.5&cycles=20");
  EXPECT_NE(table.out.find("project demo: 12 failing cycles (the last 20 asked for)"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("share 20%"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("confidence 90% -> 30%"), std::string::npos) << table.out;
  const CliRun json = qprio::testing::run_qprio({"subsets", "--server", server.url(), "--project", "demo", "--json"});
  ASSERT_EQ(json.exit_code, 0) << json.err;
  EXPECT_EQ(nlohmann::json::parse(json.out), nlohmann::json::parse(report));
  EXPECT_EQ(server.target(), "/api/v1/projects/demo/subsets");
}

TEST(SubsetsCommand, BadSharesOrCyclesAreUsageErrorsAndAnUnreachableServerIsAnError) {
  for (const std::vector<std::string>& bad : std::vector<std::vector<std::string>>{
           {"--shares", "0.1,1.5"}, {"--shares", ""}, {"--cycles", "0"}, {"--cycles", "1001"}}) {
    std::vector<std::string> argv = {"subsets", "--server", "http://127.0.0.1:1", "--project", "demo"};
    argv.insert(argv.end(), bad.begin(), bad.end());
    const CliRun run = qprio::testing::run_qprio(argv);
    EXPECT_EQ(run.exit_code, 2) << bad[0] << " " << bad[1] << ": " << run.err;
    EXPECT_NE(run.err.find(bad[0]), std::string::npos) << run.err;
  }
  EXPECT_EQ(qprio::testing::run_qprio({"subsets", "--project", "demo"}).exit_code, 2);  // no server
  const CliRun down = qprio::testing::run_qprio(
      {"subsets", "--server", "http://127.0.0.1:" + std::to_string(qprio::testing::closed_port()), "--project", "demo"});
  EXPECT_EQ(down.exit_code, 1);
  EXPECT_NE(down.err.find("qprio: error:"), std::string::npos) << down.err;
}

}  // namespace
