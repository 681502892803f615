// qprio record and prioritize against a real qpriod on an ephemeral loopback port: every runner's
// fixture recorded and read back, the order learned over cycles, each output format, the time
// budget, auth, and the fallback when qpriod answers an error.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "client/cycle_upload.h"
#include "client/junit_report.h"
#include "client/test_id.h"
#include "core/tcp/metrics.h"
#include "tests/support/temp_dir.h"
#include "tests/support/daemon.h"
#include "tests/support/cli_run.h"
#include "tests/support/paths.h"

namespace {

namespace fs = std::filesystem;
using qprio::testing::CliRun;
using qprio::client::IdFormat;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) out.push_back(line);
  return out;
}

using qprio::testing::TempDir;

// The real qprio binary, run in `cwd` (pytest ids look at the file system there).
CliRun qprio(const std::vector<std::string>& args, const std::string& stdin_text = {}, const fs::path& cwd = {}) {
  return qprio::testing::run_qprio(args, stdin_text, {}, cwd);
}

nlohmann::json get_json(const qprio::testing::Daemon& daemon, const std::string& path, const std::string& token = {}) {
  auto client = daemon.client(token);
  const auto res = client.Get(path);
  if (!res) throw std::runtime_error("no answer for " + path);
  if (res->status != 200) throw std::runtime_error(path + " -> " + std::to_string(res->status) + " " + res->body);
  return nlohmann::json::parse(res->body);
}

struct StoredResult {
  std::string verdict;
  double duration = 0;
  bool flaky = false;
  int runs = 0;
};

// What qpriod committed for one cycle, read back through GET /api/v1/projects/{p}/cycles/{c}.
std::map<std::string, StoredResult> stored_results(const qprio::testing::Daemon& daemon, const std::string& project,
                                                   const std::string& cycle) {
  const auto answer = get_json(daemon, "/api/v1/projects/" + project + "/cycles/" + cycle);
  if (answer["project"] != project || answer["cycle"] != cycle)
    throw std::runtime_error("read back the wrong cycle: " + answer.dump());
  std::map<std::string, StoredResult> out;
  for (const auto& item : answer["results"]) {
    StoredResult r;
    r.verdict = item["verdict"].get<std::string>();
    r.duration = item["duration"].get<double>();
    r.flaky = item["flaky"].get<bool>();
    r.runs = item["runs"].get<int>();
    if (!out.emplace(item["test"].get<std::string>(), r).second)
      throw std::runtime_error("a test appears twice: " + item.dump());
  }
  return out;
}

// The merged result each test should have, from the parsed report (the client side of the contract).
struct Expected {
  bool failed = false, passed = false, skipped_only = true, marked_flaky = false;
  double duration = 0;
  int runs = 0;
};

std::map<std::string, Expected> expected_from(const fs::path& report, IdFormat format,
                                              const qprio::client::FileExists& exists) {
  const std::vector<qprio::client::JunitReport> reports = {qprio::client::parse_junit_file(report)};
  const auto upload = qprio::client::build_cycle_upload("x", reports, format, exists);
  std::map<std::string, Expected> out;
  for (const auto& r : upload.body["results"]) {
    Expected& e = out[r["test"].get<std::string>()];
    const std::string v = r["verdict"].get<std::string>();
    e.failed |= v == "failed" || v == "error";
    e.passed |= v == "passed";
    e.skipped_only &= v == "skipped";
    e.marked_flaky |= r.value("flaky", false);
    e.duration += r["duration"].get<double>();
    ++e.runs;
  }
  return out;
}

struct FixtureCase {
  const char* file;
  const char* id_format;
};

class RecordFixture : public ::testing::TestWithParam<FixtureCase> {};

TEST_P(RecordFixture, RecordedAndReadBack) {
  qprio::testing::Daemon daemon;
  const FixtureCase fc = GetParam();
  const fs::path report = qprio::testing::fixtures_dir() / "junit" / fc.file;
  // pytest ids look for the module on disk: give them the tree pytest ran in.
  TempDir tree;
  fs::create_directories(tree.path() / "tests/unit");
  std::ofstream(tree.path() / "tests/unit/test_parser.py") << "\n";
  const std::string project = "fixture-" + std::string(fc.id_format);
  const CliRun run = qprio({"record", "--server", daemon.base_url(), "--project", project, "--cycle", "c1",
                         "--id-format", fc.id_format, report.string()},
                        {}, tree.path());
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("for cycle c1 of project " + project), std::string::npos) << run.out;
  EXPECT_EQ(run.err, "");

  const auto format = *qprio::client::parse_id_format(fc.id_format);
  const auto expected = expected_from(report, format, qprio::client::file_exists_under(tree.path().string()));
  const auto stored = stored_results(daemon, project, "c1");
  ASSERT_EQ(stored.size(), expected.size()) << fc.file;
  std::size_t failures = 0;
  for (const auto& [test, e] : expected) {
    ASSERT_EQ(stored.count(test), 1u) << "not stored: " << test;
    const StoredResult& s = stored.at(test);
    if (e.failed) {
      ++failures;
      EXPECT_TRUE(s.verdict == "failed" || s.verdict == "error") << test << " stored as " << s.verdict;
    } else if (e.skipped_only) {
      EXPECT_EQ(s.verdict, "skipped") << test;
    } else {
      EXPECT_EQ(s.verdict, "passed") << test;
    }
    EXPECT_NEAR(s.duration, e.duration, 1e-9) << test;
    EXPECT_EQ(s.flaky, (e.failed && e.passed) || e.marked_flaky) << test;
    EXPECT_EQ(s.runs, e.runs) << test;
  }
  const auto summary = get_json(daemon, "/api/v1/projects/" + project);
  EXPECT_EQ(summary["cycles"], 1);
  EXPECT_EQ(summary["failures"].get<std::size_t>(), failures);
}

INSTANTIATE_TEST_SUITE_P(Runners, RecordFixture,
                         ::testing::Values(FixtureCase{"pytest.xml", "pytest"}, FixtureCase{"pytest.xml", "canonical"},
                                           FixtureCase{"gtest.xml", "gtest"}, FixtureCase{"ctest.xml", "ctest"},
                                           FixtureCase{"TEST-com.example.CalculatorTest.xml", "canonical"},
                                           FixtureCase{"jest-junit.xml", "canonical"},
                                           FixtureCase{"go-junit-report.xml", "ctest"}),
                         [](const auto& info) {
                           std::string name = std::string(info.param.file) + "_" + info.param.id_format;
                           for (char& c : name)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return name;
                         });

TEST(RecordFlaky, SurefireFlakyTestIsStoredPassedAndFlaky) {
  qprio::testing::Daemon daemon;
  const fs::path report = qprio::testing::fixtures_dir() / "junit" / "TEST-com.example.CalculatorTest.xml";
  const CliRun run = qprio({"record", "--server", daemon.base_url(), "--project", "maven", "--cycle", "1", report.string()});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  // The daemon's counts first (distinct tests stored), then what the reports held.
  EXPECT_NE(run.out.find("recorded 5 tests (2 failures)"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("from 5 results in the reports (1 skipped, 1 flaky)"), std::string::npos) << run.out;
  const auto stored = stored_results(daemon, "maven", "1");
  // flakyFailure: failed, then passed on rerun -> passed and flaky, one run of the final duration.
  const StoredResult& flaky = stored.at("com.example.CalculatorTest.loadsRemoteRates");
  EXPECT_EQ(flaky.verdict, "passed");
  EXPECT_TRUE(flaky.flaky);
  EXPECT_EQ(flaky.runs, 1);
  EXPECT_NEAR(flaky.duration, 1.502, 1e-9);
  // rerunFailure / rerunError: failed on every rerun -> failed (error), one run per attempt, not flaky.
  const StoredResult& rerun = stored.at("com.example.CalculatorTest.dividesByZero");
  EXPECT_EQ(rerun.verdict, "failed");
  EXPECT_FALSE(rerun.flaky);
  EXPECT_EQ(rerun.runs, 3);
  EXPECT_EQ(stored.at("com.example.CalculatorTest.parsesLocale(String)[2]").verdict, "error");
  EXPECT_EQ(stored.at("com.example.CalculatorTest.addsTwoNumbers").verdict, "passed");
  EXPECT_FALSE(stored.at("com.example.CalculatorTest.addsTwoNumbers").flaky);
  const auto summary = get_json(daemon, "/api/v1/projects/maven");
  EXPECT_EQ(summary["failures"], 2);
}

TEST(RecordRetry, SameCycleAgainIsAcknowledgedUnchanged) {
  qprio::testing::Daemon daemon;
  const std::string report = (qprio::testing::fixtures_dir() / "junit" / "ctest.xml").string();
  const std::vector<std::string> args = {"record", "--server", daemon.base_url(), "--project", "retry",
                                         "--cycle", "7", "--id-format", "ctest", report};
  ASSERT_EQ(qprio(args).exit_code, 0);
  const CliRun again = qprio(args);
  EXPECT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.out.find("already recorded"), std::string::npos) << again.out;
  EXPECT_EQ(get_json(daemon, "/api/v1/projects/retry")["cycles"], 1);
}

// A JUnit file for one cycle of a synthetic suite: `failing` fail, every test takes `seconds`.
fs::path write_cycle(const fs::path& dir, int cycle, const std::vector<std::string>& tests,
                     const std::set<std::string>& failing, const std::map<std::string, double>& seconds) {
  const fs::path file = dir / ("cycle-" + std::to_string(cycle) + ".xml");
  std::ofstream out(file);
  out << "<?xml version=\"1.0\"?>\n<testsuites><testsuite name=\"suite\">\n";
  for (const std::string& t : tests) {
    const auto dot = t.rfind('.');
    out << "<testcase classname=\"" << t.substr(0, dot) << "\" name=\"" << t.substr(dot + 1) << "\" time=\""
        << seconds.at(t) << "\">";
    if (failing.count(t)) out << "<failure message=\"boom\"/>";
    out << "</testcase>\n";
  }
  out << "</testsuite></testsuites>\n";
  return file;
}

class LearnedOrder : public ::testing::Test {
 protected:
  void SetUp() override {
    for (int i = 0; i < 12; ++i) tests_.push_back("suite.Module" + std::to_string(i % 3) + ".test_" + std::to_string(i));
    failing_ = {tests_[4], tests_[9], tests_[11]};
    for (std::size_t i = 0; i < tests_.size(); ++i) seconds_[tests_[i]] = 10.0 + static_cast<double>(i);
    for (int cycle = 1; cycle <= 6; ++cycle) {
      const fs::path report = write_cycle(dir_.path(), cycle, tests_, failing_, seconds_);
      const CliRun run = qprio({"record", "--server", daemon_.base_url(), "--project", "learn", "--cycle",
                             std::to_string(cycle), report.string()});
      ASSERT_EQ(run.exit_code, 0) << run.err;
    }
    for (const auto& t : tests_) list_ += t + "\n";
  }
  CliRun prioritize(std::vector<std::string> extra) {
    std::vector<std::string> args = {"prioritize", "--server", daemon_.base_url(), "--project", "learn",
                                     "--tests-from", "-"};
    args.insert(args.end(), extra.begin(), extra.end());
    return qprio(args, list_);
  }

  qprio::testing::Daemon daemon_;
  TempDir dir_;
  std::vector<std::string> tests_;
  std::set<std::string> failing_;
  std::map<std::string, double> seconds_;
  std::string list_;
};

TEST_F(LearnedOrder, FailingTestsComeFirst) {
  const CliRun run = prioritize({});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto order = lines_of(run.out);
  ASSERT_EQ(order.size(), tests_.size());
  EXPECT_EQ(std::set<std::string>(order.begin(), order.begin() + 3), failing_) << run.out;
  EXPECT_EQ(std::set<std::string>(order.begin(), order.end()), std::set<std::string>(tests_.begin(), tests_.end()));
}

TEST_F(LearnedOrder, OrderWithoutAListCoversEveryKnownTest) {
  const CliRun run = qprio({"prioritize", "--server", daemon_.base_url(), "--project", "learn"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto order = lines_of(run.out);
  EXPECT_EQ(std::set<std::string>(order.begin(), order.end()), std::set<std::string>(tests_.begin(), tests_.end()));
  ASSERT_GE(order.size(), 3u);
  EXPECT_EQ(std::set<std::string>(order.begin(), order.begin() + 3), failing_);
}

TEST_F(LearnedOrder, GtestFilterSelectsExactlyTheTests) {
  const CliRun run = prioritize({"--format", "gtest-filter"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  ASSERT_EQ(run.out.back(), '\n');
  std::set<std::string> selected;
  std::istringstream in(run.out.substr(0, run.out.size() - 1));
  for (std::string part; std::getline(in, part, ':');) selected.insert(part);
  EXPECT_EQ(selected, std::set<std::string>(tests_.begin(), tests_.end()));
}

TEST_F(LearnedOrder, CtestRegexSelectsExactlyTheTests) {
  const CliRun run = prioritize({"--format", "ctest-regex"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const std::regex re(lines_of(run.out).at(0), std::regex::ECMAScript);
  for (const auto& t : tests_) EXPECT_TRUE(std::regex_search(t, re)) << t;
  for (const char* decoy : {"suite.Module0.test_1", "suite.Module1.test_10x", "xsuite.Module0.test_0", "suiteXModule0.test_0"})
    EXPECT_FALSE(std::regex_search(std::string(decoy), re)) << decoy;
}

TEST_F(LearnedOrder, MavenAndPytestFormats) {
  const CliRun maven = prioritize({"--format", "maven"});
  ASSERT_EQ(maven.exit_code, 0) << maven.err;
  const std::string value = lines_of(maven.out).at(0);
  for (int m = 0; m < 3; ++m) EXPECT_NE(value.find("suite/Module" + std::to_string(m) + ".java#"), std::string::npos) << value;
  const CliRun pytest = prioritize({"--format", "pytest"});
  ASSERT_EQ(pytest.exit_code, 0) << pytest.err;
  const auto ids = lines_of(pytest.out);
  ASSERT_EQ(ids.size(), tests_.size());
  // Without the file system: only components starting with "Test" are classes (pytest's default
  // python_classes), so Module0 is a module, wherever qprio runs.
  for (const auto& id : ids) EXPECT_TRUE(std::regex_match(id, std::regex("suite/Module[0-2]\\.py::test_[0-9]+"))) << id;
}

TEST_F(LearnedOrder, JsonIsTheServersAnswer) {
  const CliRun run = prioritize({"--format", "json", "--cycle", "next"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto answer = nlohmann::json::parse(run.out);
  EXPECT_EQ(answer["project"], "learn");
  EXPECT_EQ(answer["order"].size(), tests_.size());
  EXPECT_TRUE(answer.contains("model_version"));
}

TEST_F(LearnedOrder, TimeBudgetPrintsTheServersSelectionWhichFillsKnapsackStyle) {
  const CliRun json = prioritize({"--format", "json", "--time-budget", "45s"});
  ASSERT_EQ(json.exit_code, 0) << json.err;
  const auto answer = nlohmann::json::parse(json.out);
  ASSERT_TRUE(answer.contains("selected")) << json.out;
  const std::size_t selected = answer["selected"].get<std::size_t>();
  const CliRun run = prioritize({"--time-budget", "45s"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto order = lines_of(run.out);
  // qpriod decides: exactly order[:selected] is printed, in its order (one request, no budget fill here).
  ASSERT_EQ(order.size(), selected);
  EXPECT_LT(order.size(), tests_.size());
  double total = 0;
  for (std::size_t i = 0; i < order.size(); ++i) {
    EXPECT_EQ(order[i], answer["order"][i].get<std::string>());
    total += seconds_.at(order[i]);
  }
  EXPECT_LE(total, 45.0);
  // The server's fill is knapsack-style: nothing left out would still have fitted.
  std::set<std::string> chosen(order.begin(), order.end());
  for (const auto& t : tests_)
    if (!chosen.count(t)) {
      EXPECT_GT(total + seconds_.at(t), 45.0) << t << " would have fitted";
    }
  EXPECT_NE(run.err.find("qprio: time budget 45 s -> "), std::string::npos) << run.err;
  // 1h is more than the whole suite takes: every test is printed.
  EXPECT_EQ(lines_of(prioritize({"--time-budget", "1h"}).out).size(), tests_.size());
}

TEST_F(LearnedOrder, ServedOrderIsScoredWhenTheCycleArrives) {
  // --no-executed-order: the report's order is not the run's, so qpriod scores the order it served.
  ASSERT_EQ(prioritize({"--cycle", "7"}).exit_code, 0);
  const fs::path report = write_cycle(dir_.path(), 7, tests_, failing_, seconds_);
  ASSERT_EQ(qprio({"record", "--server", daemon_.base_url(), "--project", "learn", "--cycle", "7",
                   "--no-executed-order", report.string()})
                .exit_code,
            0);
  const auto evaluation = get_json(daemon_, "/api/v1/projects/learn/evaluation");
  ASSERT_FALSE(evaluation["cycles"].empty());
  const auto& last = evaluation["cycles"].back();
  EXPECT_EQ(last["cycle"], "7");
  EXPECT_EQ(last["source"], "served");
  EXPECT_GT(last["apfd"].get<double>(), 0.7);  // the failing three were served first
}

TEST_F(LearnedOrder, RecordSendsTheReportsOrderAndTheEvaluationScoresIt) {
  // By default the reports' testcase order is the order that ran (here: the suite's declared order,
  // not the served one), and the evaluation scores that order.
  ASSERT_EQ(prioritize({"--cycle", "8"}).exit_code, 0);
  const fs::path report = write_cycle(dir_.path(), 8, tests_, failing_, seconds_);
  ASSERT_EQ(qprio({"record", "--server", daemon_.base_url(), "--project", "learn", "--cycle", "8", report.string()})
                .exit_code,
            0);
  const auto evaluation = get_json(daemon_, "/api/v1/projects/learn/evaluation");
  ASSERT_FALSE(evaluation["cycles"].empty());
  const auto& last = evaluation["cycles"].back();
  EXPECT_EQ(last["cycle"], "8");
  EXPECT_EQ(last["source"], "executed");
  std::vector<qprio::tcp::RankedOutcome> ran;
  const std::set<std::string> failing(failing_.begin(), failing_.end());
  for (const auto& t : tests_) ran.push_back({failing.count(t) > 0, seconds_.at(t)});
  EXPECT_NEAR(last["apfd"].get<double>(), *qprio::tcp::apfd(ran), 1e-9);
}

TEST(ServerErrors, RejectedRequestFallsBackUnlessStrict) {
  qprio::testing::Daemon daemon;
  const std::string list = "a.one\nb.two\n";
  // An invalid project name: qpriod answers 400, qprio prints the list as given.
  const CliRun run = qprio({"prioritize", "--server", daemon.base_url(), "--project", "no spaces allowed",
                         "--tests-from", "-"}, list);
  EXPECT_EQ(run.exit_code, 0);
  EXPECT_EQ(run.out, list);
  EXPECT_NE(run.err.find("400"), std::string::npos) << run.err;
  EXPECT_NE(qprio({"prioritize", "--strict", "--server", daemon.base_url(), "--project", "no spaces allowed",
                   "--tests-from", "-"}, list).exit_code,
            0);
}

TEST(ServerErrors, TokenIsRequiredAndSent) {
  qprio::testing::Daemon daemon(qprio::testing::DaemonOptions::with_env({{"QPRIO_TOKEN", "e2e-token"}}));
  const std::string report = (qprio::testing::fixtures_dir() / "junit" / "ctest.xml").string();
  const CliRun anonymous = qprio({"record", "--server", daemon.base_url(), "--project", "auth", "--cycle", "1", report});
  EXPECT_EQ(anonymous.exit_code, 0);
  EXPECT_NE(anonymous.err.find("401"), std::string::npos) << anonymous.err;
  const CliRun strict =
      qprio({"record", "--strict", "--server", daemon.base_url(), "--project", "auth", "--cycle", "1", report});
  EXPECT_NE(strict.exit_code, 0);
  const CliRun authorised = qprio({"record", "--server", daemon.base_url(), "--project", "auth", "--token", "e2e-token",
                                "--cycle", "1", report});
  EXPECT_EQ(authorised.exit_code, 0) << authorised.err;
  EXPECT_EQ(get_json(daemon, "/api/v1/projects/auth", "e2e-token")["cycles"], 1);
}

TEST(PytestIds, RecordDetectsPytestsReportAndPrioritizeWarnsOnForeignIds) {
  qprio::testing::Daemon daemon;
  TempDir elsewhere;  // not pytest's root directory: the ids must not depend on it
  const std::string report = (qprio::testing::fixtures_dir() / "junit" / "pytest.xml").string();
  const CliRun record = qprio({"record", "--server", daemon.base_url(), "--project", "py", "--cycle", "1", report}, {},
                              elsewhere.path());
  ASSERT_EQ(record.exit_code, 0) << record.err;
  const auto stored = stored_results(daemon, "py", "1");
  EXPECT_TRUE(stored.count("tests/unit/test_parser.py::TestTokenizer::TestNested::test_inner"));
  EXPECT_TRUE(stored.count("tests/unit/test_parser.py::test_doubles[2-5]"));
  // What `pytest --collect-only -q` prints is known...
  const CliRun known = qprio({"prioritize", "--server", daemon.base_url(), "--project", "py", "--format", "json",
                              "--tests-from", "-"},
                             "tests/unit/test_parser.py::test_doubles[2-5]\ntests/unit/test_parser.py::test_parses_empty\n");
  ASSERT_EQ(known.exit_code, 0) << known.err;
  EXPECT_EQ(nlohmann::json::parse(known.out)["unknown_tests"], 0) << known.out;
  EXPECT_EQ(known.err.find("warning"), std::string::npos) << known.err;
  // ...and ids in another format are not, which prioritize says.
  const CliRun foreign = qprio({"prioritize", "--server", daemon.base_url(), "--project", "py", "--tests-from", "-"},
                               "tests.unit.test_parser.test_doubles[2-5]\n");
  EXPECT_EQ(foreign.exit_code, 0);
  EXPECT_NE(foreign.err.find("none of the 1 requested tests is known"), std::string::npos) << foreign.err;
}

}  // namespace
