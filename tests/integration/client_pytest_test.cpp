// The pytest plugin (the package client/pytest/qprio_pytest/) with Debian's real pytest against a real qpriod:
// four cycles of tests/fixtures/pytest_project (parametrized ids with spaces, brackets, slashes and a
// glob character, a nested class in a subdirectory, a module named Widget_test.py, always-failing
// tests, a flaky one, skip and xfail). The execution order is observed by the fixture's own hook
// (conftest.py logs every test body and module fixture set-up), never inferred from our output.
// ctest-label: slow (real pytest / Jest / ctest runs, several cycles each)

#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "core/tcp/metrics.h"
#include "tests/support/daemon.h"
#include "tests/support/git_checkout.h"
#include "tests/support/paths.h"
#include "tests/support/run_command.h"
#include "tests/support/text.h"
#include "tests/support/runner_env.h"
#include "tests/support/temp_dir.h"

namespace {

namespace fs = std::filesystem;

// "c" + "3" (built by appending: GCC 12 warns falsely about operator+ on a temporary here).
std::string client_id(const char* prefix, int n) {
  std::string id(prefix);
  id.append(std::to_string(n));
  return id;
}
using qprio::testing::CommandRun;
using qprio::testing::TempDir;

const std::set<std::string> kAlwaysFailing = {"tests/test_x_failing.py::test_always_fails",
                                              "tests/sub/test_nested.py::TestOuter::TestInner::test_always_fails_nested"};

// Debian's python3-pytest (deploy/install-deps.sh installs it). Missing pytest fails the test.
std::string python_with_pytest() {
  for (const std::string candidate : {"/usr/bin/python3", "python3"}) {
    if (qprio::testing::run_command({candidate, "-c", "import pytest"}).exit_code == 0) return candidate;
  }
  return {};
}

struct PytestRun {
  CommandRun run;
  std::vector<std::string> executed;  // node ids in execution order, from the fixture's hook
  std::vector<std::string> setups;    // module fixture set-ups, in order
  std::vector<std::string> collected;  // what pytest collected, in its final order
};

// qpriod's order for `tests` right now (the same request the plugin makes; the answer depends only on
// the model, the list and the change), restricted to `ran`.
std::vector<std::string> daemon_order(const qprio::testing::Daemon& daemon, const std::vector<std::string>& tests,
                                      const std::vector<std::string>& ran,
                                      const std::optional<std::vector<std::string>>& changed = std::nullopt) {
  auto client = daemon.client();
  nlohmann::json body = {{"tests", tests}};
  if (changed) body["changed_files"] = *changed;
  const auto res = client.Post("/api/v1/projects/py/prioritize", body.dump(), "application/json");
  if (!res || res->status != 200) throw std::runtime_error("prioritize failed");
  const std::set<std::string> keep(ran.begin(), ran.end());
  std::vector<std::string> out;
  const nlohmann::json answer = nlohmann::json::parse(res->body);
  for (const auto& id : answer["order"])
    if (keep.count(id.get<std::string>())) out.push_back(id.get<std::string>());
  return out;
}

class PytestPlugin : public ::testing::Test {
 protected:
  void SetUp() override {
    python_ = python_with_pytest();
    ASSERT_FALSE(python_.empty()) << "no python3 with pytest: install python3-pytest (deploy/install-deps.sh)";
    qprio::testing::copy_tree(qprio::testing::fixtures_dir() / "pytest_project", project_.path());
  }

  // pytest in the project copy; `plugin` loads qprio_pytest from the source tree.
  PytestRun pytest(int cycle, bool plugin, std::vector<std::string> env, std::vector<std::string> args = {}) {
    const fs::path log = project_.path() / ("order-" + std::to_string(runs_++) + ".log");
    env.push_back("FIXTURE_LOG=" + log.string());
    env.push_back("FIXTURE_CYCLE=" + std::to_string(cycle));
    env.push_back("PYTHONDONTWRITEBYTECODE=1");
    env.push_back("PYTHONPATH=" + (fs::path(QPRIO_SOURCE_DIR) / "client" / "pytest").string());
    std::vector<std::string> argv = {python_, "-m", "pytest", "-p", "no:cacheprovider"};
    if (plugin) {
      argv.push_back("-p");
      argv.push_back("qprio_pytest");
    }
    argv.insert(argv.end(), args.begin(), args.end());
    PytestRun r;
    r.run = qprio::testing::run_command(argv, env, project_.path(), std::chrono::seconds(120));
    r.executed = qprio::testing::log_lines(log, "run ");
    r.setups = qprio::testing::log_lines(log, "setup ");
    r.collected = qprio::testing::log_lines(log, "collected ");
    return r;
  }

  std::vector<std::string> daemon_env(const qprio::testing::Daemon& daemon, const std::string& cycle) {
    return {"QPRIO_SERVER=" + daemon.base_url(), "QPRIO_PROJECT=py", "QPRIO_CYCLE=" + cycle};
  }

  std::string python_;
  TempDir project_;
  int runs_ = 0;
};

using qprio::testing::count_lines_with;

TEST_F(PytestPlugin, CyclesRunInQpriodsOrderWithTheAlwaysFailingTestsEarlyAndTheSameExitCode) {
  qprio::testing::Daemon daemon;
  const PytestRun baseline = pytest(1, false, {});
  ASSERT_EQ(baseline.executed.size(), 16u) << baseline.run.out << baseline.run.err;  // 17 collected, 1 skipped
  ASSERT_EQ(baseline.collected.size(), 17u);
  for (int cycle = 1; cycle <= 5; ++cycle) {
    const PytestRun without = pytest(cycle, false, {});
    // What qpriod answers for pytest's collection before the run: the plugin must run exactly that.
    const std::vector<std::string> expected = daemon_order(daemon, baseline.collected, without.executed);
    const PytestRun with = pytest(cycle, true, daemon_env(daemon, client_id("c", cycle)));
    EXPECT_EQ(with.run.exit_code, without.run.exit_code) << "cycle " << cycle << "\n" << with.run.out << with.run.err;
    EXPECT_EQ(with.run.exit_code, 1) << with.run.out;
    EXPECT_NE(with.run.out.find("qprio: recorded 17 tests"), std::string::npos) << with.run.out << with.run.err;
    EXPECT_EQ(count_lines_with(with.run.out + with.run.err, "warning"), 0u) << with.run.out << with.run.err;
    EXPECT_EQ(with.executed, expected) << "cycle " << cycle << ": not qpriod's order";
    if (cycle == 1) {
      EXPECT_EQ(with.executed, without.executed) << "no history: pytest's order (cold start)";
    }
    // From cycle 4 (three cycles of history) the always-failing tests execute first: qpriod's agent
    // ranks the tests that failed in their last run ahead of the rest (the flaky test failed in cycle 2
    // only), and the plugin runs exactly that order.
    if (cycle >= 4) {
      ASSERT_GE(with.executed.size(), kAlwaysFailing.size());
      const std::set<std::string> head(with.executed.begin(),
                                       with.executed.begin() + static_cast<std::ptrdiff_t>(kAlwaysFailing.size()));
      EXPECT_EQ(head, kAlwaysFailing) << "cycle " << cycle << ": the always-failing tests did not run first";
    }
  }
  // Stored with pytest's node ids exactly, and pytest's outcomes mapped to verdicts.
  const auto stored = qprio::testing::get_json(daemon, "/api/v1/projects/py/cycles/c2");
  std::map<std::string, std::string> verdicts;
  for (const auto& r : stored["results"]) verdicts[r["test"].get<std::string>()] = r["verdict"].get<std::string>();
  EXPECT_EQ(verdicts.size(), 17u) << stored.dump();
  EXPECT_EQ(verdicts["tests/test_params.py::test_param[a b]"], "passed");
  EXPECT_EQ(verdicts["tests/test_params.py::test_param[x[1]]"], "passed");
  EXPECT_EQ(verdicts["tests/test_params.py::test_param[p/q]"], "passed");
  EXPECT_EQ(verdicts["tests/test_params.py::test_param[*]"], "passed");
  EXPECT_EQ(verdicts["tests/Widget_test.py::test_widget"], "passed");
  EXPECT_EQ(verdicts["tests/Widget_test.py::TestWidget::test_method"], "passed");
  EXPECT_EQ(verdicts["tests/sub/test_nested.py::TestOuter::TestInner::test_inner"], "passed");
  EXPECT_EQ(verdicts["tests/sub/test_nested.py::TestOuter::TestInner::test_always_fails_nested"], "failed");
  EXPECT_EQ(verdicts["tests/test_flaky.py::test_flaky"], "failed");  // cycle 2 is its failing one
  EXPECT_EQ(verdicts["tests/test_marks.py::test_skipped"], "skipped");
  EXPECT_EQ(verdicts["tests/test_marks.py::test_xfail"], "skipped");
}

TEST_F(PytestPlugin, AnImportErrorStillExitsTwoAndIsRecordedAsAnError) {
  qprio::testing::Daemon daemon;
  std::ofstream(project_.path() / "tests" / "test_broken.py") << "import qprio_no_such_module\n\ndef test_x():\n    pass\n";
  const PytestRun without = pytest(1, false, {});
  const PytestRun with = pytest(1, true, daemon_env(daemon, "broken-1"));
  EXPECT_EQ(without.run.exit_code, 2) << without.run.out;
  EXPECT_EQ(with.run.exit_code, 2) << with.run.out << with.run.err;
  EXPECT_TRUE(with.executed.empty());  // pytest stops after collection errors; the plugin does not change that
  const auto stored = qprio::testing::get_json(daemon, "/api/v1/projects/py/cycles/broken-1");
  ASSERT_EQ(stored["results"].size(), 1u) << stored.dump();
  EXPECT_EQ(stored["results"][0]["test"], "tests/test_broken.py");
  EXPECT_EQ(stored["results"][0]["verdict"], "error");
}

TEST_F(PytestPlugin, DaemonDownKeepsPytestsOrderWithOneWarningAndTheSameExitCode) {
  const std::vector<std::string> env = {"QPRIO_SERVER=http://127.0.0.1:" + std::to_string(qprio::testing::closed_port()),
                                        "QPRIO_PROJECT=py", "QPRIO_CYCLE=down-1"};
  const PytestRun without = pytest(1, false, {});
  const PytestRun with = pytest(1, true, env);
  EXPECT_EQ(with.run.exit_code, without.run.exit_code) << with.run.out << with.run.err;
  EXPECT_EQ(with.executed, without.executed);
  const std::string all = with.run.out + with.run.err;
  EXPECT_EQ(count_lines_with(all, "qprio: warning"), 1u) << all;  // one line says it all
  EXPECT_EQ(count_lines_with(all, "running in pytest's own order; results will not be recorded"), 1u) << all;
  // --qprio-strict fails instead.
  const PytestRun strict = pytest(1, true, env, {"--qprio-strict"});
  EXPECT_NE(strict.run.exit_code, without.run.exit_code);
  EXPECT_NE(strict.run.exit_code, 0);
}

TEST_F(PytestPlugin, ASlowDaemonTimesOutIntoPytestsOrder) {
  // A listening socket nobody accepts on: connecting works, no answer ever comes.
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  ASSERT_EQ(::listen(fd, 16), 0);
  socklen_t len = sizeof addr;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  const std::vector<std::string> env = {"QPRIO_SERVER=http://127.0.0.1:" + std::to_string(ntohs(addr.sin_port)),
                                        "QPRIO_PROJECT=py", "QPRIO_CYCLE=slow-1"};
  const PytestRun without = pytest(1, false, {});
  const PytestRun with = pytest(1, true, env, {"--qprio-timeout", "1"});
  ::close(fd);
  EXPECT_EQ(with.run.exit_code, without.run.exit_code) << with.run.out << with.run.err;
  EXPECT_EQ(with.executed, without.executed);
  EXPECT_EQ(count_lines_with(with.run.out + with.run.err, "qprio: warning"), 1u) << with.run.out << with.run.err;
  EXPECT_EQ(count_lines_with(with.run.out + with.run.err, "running in pytest's own order"), 1u)
      << with.run.out << with.run.err;
}

TEST_F(PytestPlugin, GroupModuleSetsEachModuleFixtureUpOnce) {
  qprio::testing::Daemon daemon;
  for (int cycle = 1; cycle <= 3; ++cycle) pytest(cycle, true, daemon_env(daemon, client_id("g", cycle)));
  const PytestRun baseline = pytest(4, false, {});
  // Modules in the order of their best-ranked test, each module's tests in rank order.
  std::vector<std::string> expected;
  {
    const std::vector<std::string> ranked = daemon_order(daemon, baseline.collected, baseline.executed);
    std::vector<std::string> modules;
    std::map<std::string, std::vector<std::string>> by_module;
    for (const std::string& id : ranked) {
      const std::string m = id.substr(0, id.find("::"));
      if (!by_module.count(m)) modules.push_back(m);
      by_module[m].push_back(id);
    }
    for (const std::string& m : modules) expected.insert(expected.end(), by_module[m].begin(), by_module[m].end());
  }
  const PytestRun grouped = pytest(4, true, daemon_env(daemon, "g4"), {"--qprio-group", "module"});
  EXPECT_EQ(grouped.run.exit_code, baseline.run.exit_code) << grouped.run.out << grouped.run.err;
  EXPECT_EQ(grouped.executed, expected);
  std::map<std::string, int> setups;
  for (const std::string& s : grouped.setups) ++setups[s];
  EXPECT_EQ(setups.size(), 6u);
  for (const auto& [module, n] : setups) EXPECT_EQ(n, 1) << module << " set up " << n << " times";
  // Without grouping, qpriod's order (when it interleaves modules) sets module fixtures up again.
  const PytestRun interleaved = pytest(4, true, daemon_env(daemon, "g5"));
  std::size_t module_runs = 0;
  std::string last;
  for (const std::string& id : interleaved.executed) {
    const std::string m = id.substr(0, id.find("::"));
    if (m != last) ++module_runs;
    last = m;
  }
  EXPECT_EQ(interleaved.setups.size(), module_runs);
  if (module_runs > setups.size()) {
    EXPECT_GT(interleaved.setups.size(), grouped.setups.size());
  }
}

TEST_F(PytestPlugin, ABudgetDeselectsTheTailButNeverEverything) {
  qprio::testing::Daemon daemon;
  pytest(1, true, daemon_env(daemon, "b1"));
  const PytestRun zero = pytest(2, true, daemon_env(daemon, "b2"), {"--qprio-time-budget", "0"});
  EXPECT_EQ(zero.executed.size(), 1u) << zero.run.out;
  EXPECT_NE(zero.run.out.find("deselected"), std::string::npos) << zero.run.out;
  const PytestRun ms = pytest(3, true, daemon_env(daemon, "b3"), {"--qprio-time-budget", "500ms"});
  EXPECT_GE(ms.executed.size(), 1u) << ms.run.out;
  const PytestRun bad = pytest(3, true, daemon_env(daemon, "b4"), {"--qprio-time-budget", "soon"});
  EXPECT_EQ(bad.run.exit_code, 4) << bad.run.out << bad.run.err;  // pytest's usage error
}

TEST_F(PytestPlugin, RerunsArePostedAsRunsOfOneTestAndMergedByTheDaemon) {
  // Debian's python3-pytest-rerunfailures (deploy/install-deps.sh); missing, this test fails.
  ASSERT_EQ(qprio::testing::run_command({python_, "-c", "import pytest_rerunfailures"}).exit_code, 0)
      << "install python3-pytest-rerunfailures (deploy/install-deps.sh)";
  std::ofstream(project_.path() / "tests" / "test_rerun.py")
      << "import os\n\n\ndef test_fails_once():\n"
         "    marker = os.path.join(os.path.dirname(__file__), 'ran-once')\n"
         "    first = not os.path.exists(marker)\n"
         "    open(marker, 'w').close()\n"
         "    assert not first\n";
  qprio::testing::Daemon daemon;
  const PytestRun run = pytest(1, true, daemon_env(daemon, "rerun-1"), {"--reruns", "1"});
  EXPECT_EQ(run.run.exit_code, 1) << run.run.out << run.run.err;  // the always-failing tests still fail
  const auto stored = qprio::testing::get_json(daemon, "/api/v1/projects/py/cycles/rerun-1");
  bool seen_once = false, seen_always = false;
  for (const auto& r : stored["results"]) {
    if (r["test"] == "tests/test_rerun.py::test_fails_once") {
      seen_once = true;
      EXPECT_EQ(r["runs"], 2) << r.dump();  // the failed attempt and the passing rerun
      EXPECT_EQ(r["verdict"], "failed") << r.dump();
      EXPECT_EQ(r["flaky"], true) << r.dump();
    }
    if (r["test"] == "tests/test_x_failing.py::test_always_fails") {
      seen_always = true;
      EXPECT_EQ(r["runs"], 2) << r.dump();
      EXPECT_EQ(r["verdict"], "failed") << r.dump();
      EXPECT_EQ(r["flaky"], false) << r.dump();
    }
  }
  EXPECT_TRUE(seen_once && seen_always) << stored.dump();
}

TEST(PytestPluginSubset, ParsesSharesBudgetsAndFullRunsLikeQprio) {
  // The plugin's own parsers and its line, called through Debian's python3: the same answers as
  // qprio's (tests/client/client_subset_test.cpp) and the Jest sequencer's.
  const std::string python = python_with_pytest();
  ASSERT_FALSE(python.empty()) << "no python3 with pytest: install python3-pytest (deploy/install-deps.sh)";
  const CommandRun run = qprio::testing::run_command(
      {python, "-c",
       "import qprio_pytest as q\n"
       "print([q.parse_share(t) for t in ['90%', '0.9', '100%', '0%', '101%', '90', '1.5', 'x', '']])\n"
       "print([q.parse_time_budget(t) for t in ['20%', '10m', '0', '120%', 'soon']])\n"
       "print([q.parse_full_every(t) for t in ['0', '5', '100000', '100001', '-1', 'x']])\n"
       "print([q.full_run_reason('1', None), q.full_run_reason('', 'x\\n[qprio full]\\n'), q.full_run_reason('0', 'x')])\n"
       "print(q.describe_selection({'confidence': 0.9}, {'subset': {'confidence': 0.9, 'cycles': 50, 'share': 0.23}}, 41, 400))\n"
       "print(q.describe_selection({}, {'full_run': True, 'full_run_reason': 'every 5th cycle runs everything'}, 17, 17))\n"
       "print(q.describe_selection({'time_budget': 0}, {'selected': 1}, 1, 17))\n"
       "print([q.parse_duration(t) for t in ['0', '500ms', '1h30m', '90', 'soon', '1h30']])\n"},
      {"PYTHONDONTWRITEBYTECODE=1", "PYTHONPATH=" + (fs::path(QPRIO_SOURCE_DIR) / "client" / "pytest").string()});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(run.out,
            "[0.9, 0.9, 1.0, None, None, None, None, None, None]\n"
            "[{'time_share': 0.2}, {'time_budget': 600.0}, {'time_budget': 0.0}, None, None]\n"
            "[0, 5, 100000, None, None, None]\n"
            "['QPRIO_FULL=1', 'the commit message says [qprio full]', None]\n"
            "confidence 90% over 50 failing cycles -> 23% of the expected time, 41 of 400 tests\n"
            "full run: every 5th cycle runs everything (17 tests)\n"
            "time budget 0 s -> 1 of 17 tests\n"
            "[0.0, 0.5, 5400.0, 90.0, None, None]\n");
}

TEST_F(PytestPlugin, BadSubsetValuesAreUsageErrorsNamingTheOption) {
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--qprio-time-budget", "120%"}, "--qprio-time-budget"},
      {{"--qprio-confidence", "90"}, "--qprio-confidence"},
      {{"--qprio-confidence", "1.5"}, "--qprio-confidence"},
      {{"--qprio-full-every", "-1"}, "--qprio-full-every"},
      {{"--qprio-time-budget", "10m", "--qprio-confidence", "90%"}, "cannot both be given"}};
  for (const auto& [args, named] : cases) {
    const PytestRun run = pytest(1, true, {"QPRIO_SERVER=http://127.0.0.1:1", "QPRIO_PROJECT=py"}, args);
    EXPECT_EQ(run.run.exit_code, 4) << args[0] << "\n" << run.run.out << run.run.err;  // pytest's usage error
    EXPECT_NE((run.run.out + run.run.err).find(named), std::string::npos) << run.run.out << run.run.err;
    EXPECT_TRUE(run.executed.empty());
  }
  const PytestRun env = pytest(1, true, {"QPRIO_SERVER=http://127.0.0.1:1", "QPRIO_PROJECT=py", "QPRIO_CONFIDENCE=high"});
  EXPECT_EQ(env.run.exit_code, 4);
  EXPECT_NE((env.run.out + env.run.err).find("QPRIO_CONFIDENCE"), std::string::npos) << env.run.out << env.run.err;
}

TEST_F(PytestPlugin, UnderVerboseTheLineStartsOnItsOwnLine) {
  qprio::testing::Daemon daemon;
  const PytestRun run = pytest(1, true, daemon_env(daemon, "v1"), {"-v"});
  EXPECT_EQ(run.run.exit_code, 1) << run.run.out << run.run.err;
  std::istringstream in(run.run.out);
  bool seen = false;
  for (std::string line; std::getline(in, line);) {
    if (line.find("qprio: 17 tests ordered") == std::string::npos) continue;
    seen = true;
    EXPECT_EQ(line.rfind("qprio: ", 0), 0u) << "glued to another line: " << line;
  }
  EXPECT_TRUE(seen) << run.run.out;
  EXPECT_EQ(run.run.out.find("collecting ... qprio"), std::string::npos) << run.run.out;
}

TEST_F(PytestPlugin, TheOrderThatRanIsPostedAndTheEvaluationScoresIt) {
  // --qprio-group module runs another order than qpriod served: the stored evaluation is the APFD of
  // the order pytest ran (its non-skipped tests, as the daemon scores them), with source "executed".
  qprio::testing::Daemon daemon;
  for (int cycle = 1; cycle <= 3; ++cycle) pytest(cycle, true, daemon_env(daemon, client_id("x", cycle)));
  const PytestRun grouped = pytest(4, true, daemon_env(daemon, "x4"), {"--qprio-group", "module"});
  ASSERT_NE(grouped.run.out.find("qprio: recorded 17 tests"), std::string::npos) << grouped.run.out << grouped.run.err;
  const auto stored = qprio::testing::get_json(daemon, "/api/v1/projects/py/cycles/x4");
  std::map<std::string, nlohmann::json> result;
  for (const auto& r : stored["results"]) result[r["test"].get<std::string>()] = r;
  std::vector<qprio::tcp::RankedOutcome> ran;
  for (const std::string& id : grouped.executed) {
    const nlohmann::json& r = result.at(id);
    if (r["verdict"] == "skipped") continue;
    ran.push_back({r["verdict"] == "failed" || r["verdict"] == "error", r["duration"].get<double>()});
  }
  const auto expected = qprio::tcp::apfd(ran);
  ASSERT_TRUE(expected.has_value());
  const auto evaluation = qprio::testing::get_json(daemon, "/api/v1/projects/py/evaluation");
  const nlohmann::json* x4 = nullptr;
  for (const auto& c : evaluation["cycles"])
    if (c["cycle"] == "x4") x4 = &c;
  ASSERT_NE(x4, nullptr) << evaluation.dump();
  EXPECT_EQ((*x4)["source"], "executed") << x4->dump();
  EXPECT_NEAR((*x4)["apfd"].get<double>(), *expected, 1e-9) << x4->dump();
}

TEST_F(PytestPlugin, ASkippedTestIsNotNewAfterItsFirstCycleNorWhatABudgetOfZeroRuns) {
  qprio::testing::Daemon daemon;
  pytest(1, true, daemon_env(daemon, "s1"));
  const PytestRun baseline = pytest(2, false, {});
  auto client = daemon.client();
  const auto res = client.Post("/api/v1/projects/py/prioritize", nlohmann::json({{"tests", baseline.collected}}).dump(),
                               "application/json");
  ASSERT_TRUE(res && res->status == 200);
  const nlohmann::json answer = nlohmann::json::parse(res->body);
  for (const auto& t : answer["new_tests"]) EXPECT_NE(t, "tests/test_marks.py::test_skipped") << answer.dump();
  for (int cycle = 2; cycle <= 4; ++cycle) {
    const PytestRun zero = pytest(cycle, true, daemon_env(daemon, client_id("s", cycle)), {"--qprio-time-budget", "0"});
    // A skipped test has no body to run: selecting it would execute nothing.
    ASSERT_EQ(zero.executed.size(), 1u) << "cycle " << cycle << "\n" << zero.run.out;
    EXPECT_NE(zero.executed.front(), "tests/test_marks.py::test_skipped");
  }
}

TEST_F(PytestPlugin, AConfidenceTargetSelectsASmallSubsetOnceEnoughCyclesOutweighTheFirst) {
  // The failures always sit in the two always-failing tests (and the flaky one, once). The first cycle ran
  // in collection order, every test new, and found its first failure at 80% of the time: a 90% promise on n
  // failing cycles needs the ceil(0.9 (n + 1))-th smallest share, which leaves that cycle out from n = 19.
  qprio::testing::Daemon daemon;
  for (int cycle = 1; cycle <= 19; ++cycle) pytest(cycle, true, daemon_env(daemon, client_id("k", cycle)));
  const PytestRun target = pytest(20, true, daemon_env(daemon, "k20"), {"--qprio-confidence", "90%"});
  const std::string all = target.run.out + target.run.err;
  EXPECT_EQ(target.run.exit_code, 1) << all;  // a failing test ran
  EXPECT_GE(target.executed.size(), 1u) << all;
  EXPECT_LE(target.executed.size(), 5u) << all;  // a small subset of the 16 that run
  EXPECT_TRUE(kAlwaysFailing.count(target.executed.front())) << target.executed.front();
  EXPECT_NE(all.find("qprio: confidence 90% over "), std::string::npos) << all;
  EXPECT_NE(all.find("deselected"), std::string::npos) << all;
  // QPRIO_FULL=1 runs everything, and says so.
  std::vector<std::string> env = daemon_env(daemon, "k21");
  env.push_back("QPRIO_FULL=1");
  const PytestRun full = pytest(21, true, env, {"--qprio-confidence", "90%"});
  EXPECT_EQ(full.executed.size(), 16u) << full.run.out;
  EXPECT_NE(full.run.out.find("qprio: full run: "), std::string::npos) << full.run.out;
}

TEST_F(PytestPlugin, WithFullEveryFiveEveryFifthCycleRunsEverything) {
  qprio::testing::Daemon daemon;
  // A first cycle gives every test a duration (before it, every test costs 0 s and fits any budget).
  pytest(1, true, daemon_env(daemon, "f1"));
  std::vector<int> full_cycles;
  for (int cycle = 2; cycle <= 11; ++cycle) {
    const PytestRun run =
        pytest(cycle, true, daemon_env(daemon, client_id("f", cycle)), {"--qprio-time-budget", "0", "--qprio-full-every", "5"});
    if (run.executed.size() == 16u) {
      full_cycles.push_back(cycle);
      EXPECT_NE(run.run.out.find("qprio: full run: "), std::string::npos) << run.run.out;
    } else {
      EXPECT_EQ(run.executed.size(), 1u) << "cycle " << cycle << "\n" << run.run.out;
    }
  }
  ASSERT_EQ(full_cycles.size(), 2u) << "two of ten cycles are full runs";
  EXPECT_EQ(full_cycles[1] - full_cycles[0], 5);
}

// The results the plugin posts, as its own state holds them when the session ends: a probe plugin
// (loaded after qprio_pytest with -p, importable from the project directory because `python -m`
// puts the working directory on sys.path) writes them to $PROBE_RESULTS.
void write_results_probe(const fs::path& project) {
  std::ofstream(project / "qprio_probe.py")
      << "import json, os\n"
         "import pytest\n\n\n"
         "@pytest.hookimpl(trylast=True)\n"
         "def pytest_sessionfinish(session):\n"
         "    plugin = session.config.pluginmanager.get_plugin('qprio-plugin')\n"
         "    with open(os.environ['PROBE_RESULTS'], 'w') as f:\n"
         "        json.dump(plugin.results if plugin else None, f)\n";
}

// The fixture project as a checkout: main holds the fixture, the branch changed one test module and
// added a source file.
const std::vector<std::string> kPytestBranchChange = {"src/widget.py", "tests/test_params.py"};
void make_pytest_checkout(const fs::path& project) {
  qprio::testing::commit_all_as_main(project);
  qprio::testing::commit_file(project, "src/widget.py", "WIDTH = 2\n");
  std::ofstream(project / "tests" / "test_params.py", std::ios::app) << "\n# changed on the branch\n";
  qprio::testing::git(project, {"commit", "-q", "-am", "params"});
}

TEST_F(PytestPlugin, ChangedSinceSendsGitsChangedFilesAndRunsQpriodsOrderForThem) {
  qprio::testing::Daemon daemon;
  make_pytest_checkout(project_.path());
  ASSERT_FALSE(HasFatalFailure());
  for (int cycle = 1; cycle <= 3; ++cycle) pytest(cycle, true, daemon_env(daemon, client_id("cs", cycle)));
  const PytestRun baseline = pytest(4, false, {});
  const std::vector<std::string> expected =
      daemon_order(daemon, baseline.collected, baseline.executed, kPytestBranchChange);
  std::vector<std::string> env = daemon_env(daemon, "cs4");
  env.push_back("QPRIO_CHANGED_SINCE=main");
  const PytestRun with = pytest(4, true, env);
  EXPECT_EQ(with.run.exit_code, baseline.run.exit_code) << with.run.out << with.run.err;
  EXPECT_EQ(count_lines_with(with.run.out + with.run.err, "warning"), 0u) << with.run.out << with.run.err;
  EXPECT_EQ(with.executed, expected) << "not qpriod's order for the branch's change";
  // The option wins over the environment (an unknown revision in the environment would warn).
  const std::vector<std::string> expected_next =
      daemon_order(daemon, baseline.collected, baseline.executed, kPytestBranchChange);  // cs4 was learned
  env.back() = "QPRIO_CHANGED_SINCE=no-such-rev";
  env[2] = "QPRIO_CYCLE=cs5";
  const PytestRun option = pytest(4, true, env, {"--qprio-changed-since", "main"});
  EXPECT_EQ(count_lines_with(option.run.out + option.run.err, "warning"), 0u) << option.run.out << option.run.err;
  EXPECT_EQ(option.executed, expected_next);
}

TEST_F(PytestPlugin, EachResultCarriesItsModulesPathFromTheCheckoutsTopLevel) {
  // The checkout's top level is the project's parent: rootdir-relative node ids, top-level-relative files.
  TempDir top;
  const fs::path project = top.path() / "py";
  qprio::testing::copy_tree(project_.path(), project);
  write_results_probe(project);
  qprio::testing::commit_all_as_main(top.path());
  ASSERT_FALSE(HasFatalFailure());
  std::ofstream(project / "tests" / "test_broken.py") << "import qprio_no_such_module\n";
  qprio::testing::Daemon daemon;
  const fs::path results = top.path() / "results.json";
  std::vector<std::string> env = {"QPRIO_SERVER=" + daemon.base_url(), "QPRIO_PROJECT=py", "QPRIO_CYCLE=files-1",
                                  "PROBE_RESULTS=" + results.string(), "PYTHONDONTWRITEBYTECODE=1",
                                  "PYTHONPATH=" + (fs::path(QPRIO_SOURCE_DIR) / "client" / "pytest").string()};
  const CommandRun run = qprio::testing::run_command(
      {python_, "-m", "pytest", "-p", "no:cacheprovider", "-p", "qprio_pytest", "-p", "qprio_probe",
       "--continue-on-collection-errors"},
      env, project, std::chrono::seconds(120));
  EXPECT_EQ(run.exit_code, 1) << run.out << run.err;  // the always-failing tests and the import error
  const nlohmann::json posted = nlohmann::json::parse(qprio::testing::read_text_file(results));
  ASSERT_TRUE(posted.is_array()) << posted.dump();
  EXPECT_EQ(posted.size(), 17u + 1u) << posted.dump();
  for (const auto& r : posted) {
    const std::string test = r["test"].get<std::string>();
    EXPECT_EQ(r.value("file", ""), "py/" + test.substr(0, test.find("::"))) << r.dump();
  }
  // The daemon took them.
  EXPECT_NE(run.out.find("qprio: recorded 18 tests"), std::string::npos) << run.out << run.err;
}

TEST_F(PytestPlugin, GitFailingIsOneWarningAndPytestRunsQpriodsOrderWithoutChangesAlsoStrict) {
  qprio::testing::Daemon daemon;  // the project copy is no checkout at all
  pytest(1, true, daemon_env(daemon, "nogit-1"));
  const PytestRun baseline = pytest(2, false, {});
  for (const bool strict : {false, true}) {
    // Asked again each time: the run before was learned.
    const std::vector<std::string> expected = daemon_order(daemon, baseline.collected, baseline.executed);
    std::vector<std::string> env = daemon_env(daemon, strict ? "nogit-3" : "nogit-2");
    env.push_back("QPRIO_CHANGED_SINCE=main");
    const PytestRun with = pytest(2, true, env, strict ? std::vector<std::string>{"--qprio-strict"} : std::vector<std::string>{});
    const std::string all = with.run.out + with.run.err;
    EXPECT_EQ(with.run.exit_code, baseline.run.exit_code) << all;
    EXPECT_EQ(count_lines_with(all, "qprio: warning"), 1u) << all;
    EXPECT_EQ(count_lines_with(all, "git diff --name-only main...HEAD"), 1u) << all;
    EXPECT_EQ(count_lines_with(all, "ordering without changed files"), 1u) << all;
    EXPECT_EQ(with.executed, expected);
    EXPECT_NE(all.find("qprio: recorded 17 tests"), std::string::npos) << all;
  }
}

TEST_F(PytestPlugin, TheChangeDefaultsToThePullOrMergeRequestsBase) {
  // Outside a checkout every base fails, and the one warning names the base the plugin chose (the run
  // has no cycle id, which is a warning of its own: only the change's warning is read).
  qprio::testing::Daemon daemon;
  const auto warning_of = [&](std::vector<std::string> extra) {
    std::vector<std::string> env = daemon_env(daemon, "");
    env.pop_back();  // no cycle: nothing is recorded
    env.insert(env.end(), extra.begin(), extra.end());
    const PytestRun run = pytest(1, true, env);
    std::string warnings;
    std::istringstream in(run.run.out + run.run.err);
    for (std::string line; std::getline(in, line);)
      if (line.find("without changed files") != std::string::npos) warnings += line + "\n";
    return warnings;
  };
  EXPECT_NE(warning_of({"GITHUB_BASE_REF=main"}).find("git diff --name-only origin/main...HEAD"), std::string::npos);
  EXPECT_EQ(warning_of({"GITHUB_BASE_REF="}), "");  // a push build: no base, no git, no warning
  EXPECT_NE(warning_of({"CI_MERGE_REQUEST_DIFF_BASE_SHA=0123abc"}).find("0123abc...HEAD"), std::string::npos);
  EXPECT_NE(warning_of({"GITHUB_BASE_REF=main", "QPRIO_CHANGED_SINCE=release"}).find("release...HEAD"),
            std::string::npos);
  EXPECT_EQ(warning_of({}), "");
}

TEST(PytestPluginChanges, TheChangeIsFittedToQpriodsBoundsAndTheBaseComesFromTheCi) {
  // Called through Debian's python3: a request over qpriod's bounds would be refused whole, so paths
  // that are not UTF-8 (git's bytes, kept as surrogates) or over 4,096 bytes are left out, repeats
  // merged, and a list over 100,000 files is not sent at all.
  const std::string python = python_with_pytest();
  ASSERT_FALSE(python.empty()) << "no python3 with pytest: install python3-pytest (deploy/install-deps.sh)";
  const CommandRun run = qprio::testing::run_command(
      {python, "-c",
       "import qprio_pytest as q\n"
       "print(q.fit_changed_files(['a', 'b', 'a', 'x' * 4097, 'caf\\udce9']))\n"
       "print(q.fit_changed_files(['f%d' % i for i in range(100001)])[0])\n"
       "print([q.default_changed_since(e) for e in ({'GITHUB_BASE_REF': 'main'}, {'GITHUB_BASE_REF': ''},\n"
       "       {'CI_MERGE_REQUEST_DIFF_BASE_SHA': 'abc1'}, {})])\n"},
      {"PYTHONDONTWRITEBYTECODE=1", "PYTHONPATH=" + (fs::path(QPRIO_SOURCE_DIR) / "client" / "pytest").string()});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(run.out,
            "(['a', 'b'], '2 changed paths that are not UTF-8 or longer than 4096 bytes left out')\n"
            "None\n"
            "['origin/main', '', 'abc1', '']\n");
}

}  // namespace
