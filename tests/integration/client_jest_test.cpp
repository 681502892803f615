// The Jest sequencer and reporter (client/jest/) with real Jest 30 (installed from npm, with
// jest-junit 17, into a cache under the build tree) against a real qpriod: tests/fixtures/jest_project
// has a file named with a space, an always-failing file, a flaky one (fails in cycle 1 only), a
// skipped one and a file that throws at load time. The execution order is observed by the fixture's setup file (log-order.js).
// Missing node/npm, or an npm install that fails, fails these tests: they never skip.
// ctest-label: slow (real pytest / Jest / ctest runs, several cycles each)

#include <gtest/gtest.h>

#include <filesystem>
#include <algorithm>
#include <map>
#include <optional>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <set>
#include <string>
#include <vector>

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

const std::set<std::string> kFailingFiles = {"__tests__/sub/always.test.js", "__tests__/sub/zz_load_error.test.js"};

// node_modules with jest@30 and jest-junit@17, installed once per build tree (flock: ctest -j runs
// several of these tests at once). Empty path and `why` set when it cannot be had.
fs::path jest_modules(std::string& why) {
  const fs::path cache = qprio::testing::executable_dir() / "jest-cache";
  fs::create_directories(cache);
  const fs::path modules = cache / "node_modules";
  if (fs::exists(modules / "jest" / "package.json") && fs::exists(modules / "jest-junit" / "package.json")) return modules;
  const std::string script =
      "cd " + qprio::testing::shell_quote(cache.string()) +
      " && { test -f package.json || echo '{\"name\":\"qprio-jest-cache\",\"version\":\"1.0.0\",\"private\":true}' > package.json; }"
      " && { test -f node_modules/jest/package.json && test -f node_modules/jest-junit/package.json"
      " || npm install --no-audit --no-fund --loglevel=error jest@30 jest-junit@17; }";
  const CommandRun install = qprio::testing::run_command(
      {"flock", (cache / ".lock").string(), "sh", "-c", script}, {}, {}, std::chrono::seconds(600));
  if (install.exit_code != 0 || !fs::exists(modules / "jest" / "package.json")) {
    why = "npm install jest@30 jest-junit@17 failed (exit " + std::to_string(install.exit_code) + "): " + install.out +
          install.err;
    return {};
  }
  return modules;
}

struct JestRun {
  CommandRun run;
  std::vector<std::string> executed;  // test files in the order they started
};

// qpriod's order for these test files right now, asked with the files in the given order (and the change).
std::vector<std::string> daemon_order(const qprio::testing::Daemon& daemon, const std::vector<std::string>& files,
                                      const std::optional<std::vector<std::string>>& changed = std::nullopt) {
  auto client = daemon.client();
  nlohmann::json body = {{"tests", files}};
  if (changed) body["changed_files"] = *changed;
  const auto res = client.Post("/api/v1/projects/js/prioritize", body.dump(), "application/json");
  if (!res || res->status != 200) throw std::runtime_error("prioritize failed");
  const nlohmann::json answer = nlohmann::json::parse(res->body);
  return answer["order"].get<std::vector<std::string>>();
}

class JestIntegration : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(qprio::testing::run_command({"node", "--version"}).exit_code, 0)
        << "node is missing: install nodejs and npm (deploy/install-deps.sh)";
    std::string why;
    modules_ = jest_modules(why);
    ASSERT_FALSE(modules_.empty()) << why;
    qprio::testing::copy_tree(qprio::testing::fixtures_dir() / "jest_project", project_.path());
    fs::create_directory_symlink(modules_, project_.path() / "node_modules");
  }

  // `reporter`: the reporter module to load instead of client/jest/qprio-reporter.js.
  JestRun jest(int cycle, bool qprio, std::vector<std::string> env, const fs::path& reporter = {}) {
    const fs::path log = project_.path() / ("order-" + std::to_string(runs_++) + ".log");
    env.push_back("FIXTURE_LOG=" + log.string());
    env.push_back("FIXTURE_CYCLE=" + std::to_string(cycle));
    std::vector<std::string> argv = {"npx", "jest", "--ci", "--runInBand",
                                     "--cacheDirectory=" + (project_.path() / ".jest-cache").string()};
    if (qprio) {
      const fs::path dir = fs::path(QPRIO_SOURCE_DIR) / "client" / "jest";
      argv.push_back("--testSequencer=" + (dir / "qprio-sequencer.js").string());
      argv.push_back("--reporters=default");
      argv.push_back("--reporters=" + (reporter.empty() ? dir / "qprio-reporter.js" : reporter).string());
    }
    JestRun r;
    r.run = qprio::testing::run_command(argv, env, cwd_.empty() ? project_.path() : cwd_, std::chrono::seconds(180));
    r.executed = qprio::testing::log_lines(log, "run ");
    return r;
  }

  std::vector<std::string> daemon_env(const qprio::testing::Daemon& daemon, const std::string& cycle) {
    return {"QPRIO_SERVER=" + daemon.base_url(), "QPRIO_PROJECT=js", "QPRIO_CYCLE=" + cycle};
  }

  fs::path modules_;
  TempDir project_;
  fs::path cwd_;  // where Jest runs; empty: project_
  int runs_ = 0;
};

using qprio::testing::count_lines_with;

TEST_F(JestIntegration, CyclesPutTheFailedFilesFirstAndRecordLoadErrors) {
  qprio::testing::Daemon daemon;
  int checked = 0;  // cycles whose order could be compared exactly
  for (int cycle = 1; cycle <= 5; ++cycle) {
    const JestRun without = jest(cycle, false, {});
    // qpriod's order for these files, asked before the run. Ties (no history at all in cycle 1) keep
    // the order asked in, and Jest's order of asking is its own: compare only when asking in sorted
    // and in reverse order gives the same answer.
    std::vector<std::string> files = without.executed;
    std::sort(files.begin(), files.end());
    const std::vector<std::string> expected = daemon_order(daemon, files);
    std::reverse(files.begin(), files.end());
    const bool order_is_unique = daemon_order(daemon, files) == expected;
    const JestRun with = jest(cycle, true, daemon_env(daemon, client_id("j", cycle)));
    EXPECT_EQ(with.run.exit_code, without.run.exit_code) << with.run.out << with.run.err;
    EXPECT_EQ(with.run.exit_code, 1);
    EXPECT_EQ(count_lines_with(with.run.err, "qprio: warning"), 0u) << with.run.err;
    EXPECT_NE(with.run.err.find("qprio: recorded 6 test files"), std::string::npos) << with.run.err;
    EXPECT_EQ(std::set<std::string>(with.executed.begin(), with.executed.end()),
              std::set<std::string>(without.executed.begin(), without.executed.end()));
    EXPECT_EQ(with.executed.size(), 6u) << with.run.err;
    ASSERT_GE(with.executed.size(), 2u);
    if (order_is_unique) {
      EXPECT_EQ(with.executed, expected) << "cycle " << cycle << ": not qpriod's order";
    }
    checked += order_is_unique ? 1 : 0;
    if (cycle >= 2) {  // the file that cannot load goes first once it has failed (within the first two)
      EXPECT_TRUE(with.executed[0] == "__tests__/sub/zz_load_error.test.js" ||
                  with.executed[1] == "__tests__/sub/zz_load_error.test.js")
          << "cycle " << cycle << ": " << with.executed[0] << ", " << with.executed[1];
    }
    if (cycle >= 4) {  // the always-failing files (one fails to load) run first
      const std::set<std::string> head(with.executed.begin(), with.executed.begin() + 2);
      EXPECT_EQ(head, (std::set<std::string>{"__tests__/sub/zz_load_error.test.js", "__tests__/sub/always.test.js"}))
          << "cycle " << cycle << ": " << with.executed[0] << ", " << with.executed[1];
    }
  }
  EXPECT_GE(checked, 2) << "qpriod's order kept depending on the order asked in";
  const auto stored = qprio::testing::get_json(daemon, "/api/v1/projects/js/cycles/j1");
  std::map<std::string, std::string> verdicts;
  for (const auto& r : stored["results"]) verdicts[r["test"].get<std::string>()] = r["verdict"].get<std::string>();
  EXPECT_EQ(verdicts.size(), 6u) << stored.dump();
  EXPECT_EQ(verdicts["__tests__/my file.test.js"], "passed");
  EXPECT_EQ(verdicts["__tests__/a.test.js"], "passed");
  EXPECT_EQ(verdicts["__tests__/flaky.test.js"], "failed");  // cycle 1 is its failing one
  EXPECT_EQ(verdicts["__tests__/skipped.test.js"], "skipped");
  EXPECT_EQ(verdicts["__tests__/sub/always.test.js"], "failed");
  EXPECT_EQ(verdicts["__tests__/sub/zz_load_error.test.js"], "error");
}

TEST_F(JestIntegration, DaemonDownRunsEveryFileWithOneWarningAndTheSameExitCode) {
  const std::vector<std::string> env = {"QPRIO_SERVER=http://127.0.0.1:" + std::to_string(qprio::testing::closed_port()),
                                        "QPRIO_PROJECT=js", "QPRIO_CYCLE=down"};
  const JestRun without = jest(1, false, {});
  const JestRun with = jest(1, true, env);
  EXPECT_EQ(with.run.exit_code, without.run.exit_code) << with.run.err;
  EXPECT_EQ(std::set<std::string>(with.executed.begin(), with.executed.end()),
            std::set<std::string>(without.executed.begin(), without.executed.end()));
  EXPECT_EQ(count_lines_with(with.run.err, "running Jest's own order; results will not be recorded"), 1u)
      << with.run.err;
  EXPECT_EQ(count_lines_with(with.run.err + with.run.out, "qprio: warning"), 1u) << with.run.err;  // one line in all
}

TEST_F(JestIntegration, ABudgetRunsTheSelectedFilesButNeverNone) {
  qprio::testing::Daemon daemon;
  jest(1, true, daemon_env(daemon, "b1"));
  std::vector<std::string> env = daemon_env(daemon, "b2");
  env.push_back("QPRIO_TIME_BUDGET=0");
  const JestRun zero = jest(2, true, env);
  ASSERT_EQ(zero.executed.size(), 1u) << zero.run.err;
  EXPECT_TRUE(kFailingFiles.count(zero.executed.front())) << zero.executed.front();
  EXPECT_EQ(zero.run.exit_code, 1) << zero.run.err;
}

TEST(JestSequencerSubset, ParsesSharesBudgetsAndFullRunsLikeQprio) {
  // The sequencer's own parsers and line, called through node: the same answers as qprio's and the
  // pytest plugin's; a bad value throws an error naming its variable.
  const std::string common = (fs::path(QPRIO_SOURCE_DIR) / "client" / "jest" / "qprio-common.js").string();
  const CommandRun run = qprio::testing::run_command(
      {"node", "-e",
       "const c = require(process.argv[1]);\n"
       "console.log(JSON.stringify(['90%', '0.9', '100%', '0%', '101%', '90', '1.5', 'x', ''].map(t => c.parseShare(t))));\n"
       "console.log(JSON.stringify(['20%', '10m', '0', '120%', 'soon'].map(c.parseTimeBudget)));\n"
       "console.log(JSON.stringify(['0', '5', '100000', '100001', '-1', 'x'].map(c.parseFullEvery)));\n"
       "console.log(JSON.stringify([c.fullRunReason('1', null), c.fullRunReason('', 'x\\n[qprio full]\\n'), c.fullRunReason('0', 'x')]));\n"
       "console.log(c.describeSelection({confidence: 0.9}, {subset: {confidence: 0.9, cycles: 50, share: 0.23}}, 41, 400));\n"
       "console.log(c.describeSelection({}, {full_run: true, full_run_reason: 'every 5th cycle runs everything'}, 6, 6, 'test files'));\n"
       "console.log(JSON.stringify(c.subsetFields({budget: '20%', confidence: '', fullEvery: '5'})));\n"
       "for (const cfg of [{budget: '120%'}, {confidence: '90'}, {fullEvery: '-1'}, {budget: '1m', confidence: '90%'}])\n"
       "  try { c.subsetFields(cfg); console.log('accepted'); } catch (e) { console.log(e.message.split(' ')[1]); }\n"
       "console.log(JSON.stringify(['0', '500ms', '1h30m', '90', 'soon', '1h30'].map(c.parseDuration)));\n",
       common});
  ASSERT_EQ(run.exit_code, 0) << "node is missing or failed: " << run.err;
  EXPECT_EQ(run.out,
            "[0.9,0.9,1,null,null,null,null,null,null]\n"
            "[{\"time_share\":0.2},{\"time_budget\":600},{\"time_budget\":0},null,null]\n"
            "[0,5,100000,null,null,null]\n"
            "[\"QPRIO_FULL=1\",\"the commit message says [qprio full]\",null]\n"
            "confidence 90% over 50 failing cycles -> 23% of the expected time, 41 of 400 tests\n"
            "full run: every 5th cycle runs everything (6 test files)\n"
            "{\"time_share\":0.2,\"full_every\":5}\n"
            "QPRIO_TIME_BUDGET\nQPRIO_CONFIDENCE\nQPRIO_FULL_EVERY\nQPRIO_TIME_BUDGET\n"
            "[0,0.5,5400,90,null,null]\n");
}

TEST_F(JestIntegration, ABadConfidenceFailsTheRunNamingTheVariable) {
  std::vector<std::string> env = {"QPRIO_SERVER=http://127.0.0.1:1", "QPRIO_PROJECT=js", "QPRIO_CONFIDENCE=high"};
  const JestRun run = jest(1, true, env);
  EXPECT_NE(run.run.exit_code, 0);
  EXPECT_NE((run.run.err + run.run.out).find("QPRIO_CONFIDENCE"), std::string::npos) << run.run.err;
  EXPECT_TRUE(run.executed.empty());
}

TEST_F(JestIntegration, QprioFullRunsEveryFileAndASkippedFileIsNeverWhatABudgetOfZeroRuns) {
  qprio::testing::Daemon daemon;
  jest(1, true, daemon_env(daemon, "z1"));
  for (int cycle = 2; cycle <= 3; ++cycle) {
    std::vector<std::string> env = daemon_env(daemon, client_id("z", cycle));
    env.push_back("QPRIO_TIME_BUDGET=0");
    const JestRun zero = jest(cycle, true, env);
    ASSERT_EQ(zero.executed.size(), 1u) << zero.run.err;
    EXPECT_NE(zero.executed.front(), "__tests__/skipped.test.js") << "a skipped file would run nothing";
  }
  std::vector<std::string> env = daemon_env(daemon, "z4");
  env.push_back("QPRIO_TIME_BUDGET=0");
  env.push_back("QPRIO_FULL=1");
  const JestRun full = jest(4, true, env);
  EXPECT_EQ(full.executed.size(), 6u) << full.run.err;
  EXPECT_NE(full.run.err.find("qprio: full run: "), std::string::npos) << full.run.err;
}

// qpriod's order for `files` with `changed`, when it does not depend on the order they are asked in
// (ties keep that order, and Jest's order of asking is its own); empty when it does.
std::vector<std::string> unique_order(const qprio::testing::Daemon& daemon, std::vector<std::string> files,
                                      const std::vector<std::string>& changed) {
  std::sort(files.begin(), files.end());
  const std::vector<std::string> sorted = daemon_order(daemon, files, changed);
  std::reverse(files.begin(), files.end());
  return daemon_order(daemon, files, changed) == sorted ? sorted : std::vector<std::string>{};
}

TEST_F(JestIntegration, ChangedSinceOrdersTheFilesForGitsChangeAndAGitFailureIsOneWarning) {
  // The fixture as a checkout whose branch changed one test file and added a source file.
  qprio::testing::commit_all_as_main(project_.path());
  qprio::testing::commit_file(project_.path(), "src/cart.js", "module.exports = 2;\n");
  qprio::testing::commit_file(project_.path(), "__tests__/a.test.js",
                              "test('a', () => expect(1).toBe(1));\n// changed on the branch\n");
  ASSERT_FALSE(HasFatalFailure());
  const std::vector<std::string> change = {"__tests__/a.test.js", "src/cart.js"};
  qprio::testing::Daemon daemon;
  for (int cycle = 1; cycle <= 3; ++cycle) jest(cycle, true, daemon_env(daemon, client_id("cs", cycle)));
  const JestRun without = jest(4, false, {});
  const std::vector<std::string> expected = unique_order(daemon, without.executed, change);
  std::vector<std::string> env = daemon_env(daemon, "cs4");
  env.push_back("QPRIO_CHANGED_SINCE=main");
  const JestRun with = jest(4, true, env);
  EXPECT_EQ(with.run.exit_code, without.run.exit_code) << with.run.err;
  EXPECT_EQ(count_lines_with(with.run.err + with.run.out, "qprio: warning"), 0u) << with.run.err;
  EXPECT_NE(with.run.err.find("qprio: recorded 6 test files"), std::string::npos) << with.run.err;
  EXPECT_EQ(std::set<std::string>(with.executed.begin(), with.executed.end()),
            std::set<std::string>(without.executed.begin(), without.executed.end()));
  if (!expected.empty()) {
    EXPECT_EQ(with.executed, expected) << "not qpriod's order for the branch's change";
  }
  // A base git does not know: one warning, Jest still runs every file in qpriod's order, records, and
  // QPRIO_STRICT does not turn it into a failure (the change list is an optimisation).
  for (const char* strict : {"0", "1"}) {
    std::vector<std::string> bad = daemon_env(daemon, std::string("bad-") + strict);
    bad.push_back("QPRIO_CHANGED_SINCE=origin/no-such-branch");
    bad.push_back(std::string("QPRIO_STRICT=") + strict);
    const JestRun run = jest(4, true, bad);
    const std::string all = run.run.err + run.run.out;
    EXPECT_EQ(run.run.exit_code, without.run.exit_code) << all;
    EXPECT_EQ(count_lines_with(all, "qprio: warning"), 1u) << all;
    EXPECT_EQ(count_lines_with(all, "git diff --name-only origin/no-such-branch...HEAD"), 1u) << all;
    EXPECT_EQ(count_lines_with(all, "ordering without changed files"), 1u) << all;
    EXPECT_EQ(run.executed.size(), 6u) << all;
    EXPECT_NE(run.run.err.find("qprio: recorded 6 test files"), std::string::npos) << all;
  }
}

TEST_F(JestIntegration, TheReporterPostsEachFilesPathFromTheCheckoutsTopLevel) {
  // The Jest project is the checkout's subdirectory web/: ids stay rootDir-relative, files are not.
  TempDir top;
  const fs::path web = top.path() / "web";
  qprio::testing::copy_tree(qprio::testing::fixtures_dir() / "jest_project", web);
  fs::create_directory_symlink(modules_, web / "node_modules");
  // The real reporter, subclassed to keep what it posts: this.results when the run completes.
  std::ofstream(web / "probe-reporter.js")
      << "const Base = require(process.env.QPRIO_REPORTER);\n"
         "class Probe extends Base {\n"
         "  async onRunComplete(...args) {\n"
         "    require('fs').writeFileSync(process.env.PROBE_RESULTS, JSON.stringify(this.results));\n"
         "    require('fs').writeFileSync(process.env.PROBE_RESULTS + '.order', JSON.stringify(this.executedOrder()));\n"
         "    return super.onRunComplete(...args);\n"
         "  }\n"
         "}\n"
         "module.exports = Probe;\n";
  qprio::testing::commit_all_as_main(top.path());
  ASSERT_FALSE(HasFatalFailure());
  qprio::testing::Daemon daemon;
  const fs::path results = top.path() / "results.json";
  std::vector<std::string> env = daemon_env(daemon, "files-1");
  env.push_back("PROBE_RESULTS=" + results.string());
  env.push_back("QPRIO_REPORTER=" + (fs::path(QPRIO_SOURCE_DIR) / "client" / "jest" / "qprio-reporter.js").string());
  cwd_ = web;
  const JestRun run = jest(1, true, env, web / "probe-reporter.js");
  EXPECT_NE(run.run.err.find("qprio: recorded 6 test files"), std::string::npos) << run.run.err;
  const nlohmann::json posted = nlohmann::json::parse(qprio::testing::read_text_file(results));
  ASSERT_TRUE(posted.is_array()) << posted.dump();
  EXPECT_EQ(posted.size(), 6u) << posted.dump();
  for (const auto& r : posted) EXPECT_EQ(r.value("file", ""), "web/" + r["test"].get<std::string>()) << r.dump();
  // The start order is posted as the executed order (--runInBand: exactly the order the files ran).
  const nlohmann::json order = nlohmann::json::parse(qprio::testing::read_text_file(results.string() + ".order"));
  EXPECT_EQ(order.get<std::vector<std::string>>(), run.executed) << order.dump();
}

TEST(JestChangedSince, DefaultsToThePullOrMergeRequestsBaseAndFitsQpriodsBounds) {
  const std::string common = (fs::path(QPRIO_SOURCE_DIR) / "client" / "jest" / "qprio-common.js").string();
  const CommandRun run = qprio::testing::run_command(
      {"node", "-e",
       "const c = require(process.argv[1]);\n"
       "console.log(JSON.stringify([c.defaultChangedSince({GITHUB_BASE_REF: 'main'}),\n"
       "  c.defaultChangedSince({GITHUB_BASE_REF: ''}), c.defaultChangedSince({CI_MERGE_REQUEST_DIFF_BASE_SHA: 'abc1'}),\n"
       "  c.defaultChangedSince({}), c.config().changedSince]));\n"
       "console.log(JSON.stringify(c.fitChangedFiles(['a', 'b', 'a', 'x'.repeat(4097)])));\n"
       "console.log(c.fitChangedFiles(Array.from({length: 100001}, (_, i) => 'f' + i)).files);\n",
       common},
      {"GITHUB_BASE_REF=main", "QPRIO_CHANGED_SINCE=release"});
  ASSERT_EQ(run.exit_code, 0) << "node is missing or failed: " << run.err;
  EXPECT_EQ(run.out,
            "[\"origin/main\",\"\",\"abc1\",\"\",\"release\"]\n"  // QPRIO_CHANGED_SINCE wins
            // Fitted to qpriod's bounds: repeats merged, a path over 4,096 bytes left out, a list over
            // 100,000 not sent at all (a request over the bounds would be refused whole).
            "{\"files\":[\"a\",\"b\"],\"why\":\"1 changed paths longer than 4096 bytes left out\"}\n"
            "null\n");
}

}  // namespace
