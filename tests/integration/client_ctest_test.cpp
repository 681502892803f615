// qprio with CMake 3.25's real ctest and a real GoogleTest binary (tests/fixtures/ctest_project:
// value-parameterised tests whose ctest names carry pointer bytes, names with spaces and regex
// characters, always-failing tests) against a real qpriod. No output of qprio may make ctest or
// the GoogleTest binary run zero tests; parameterised tests keep their history across a relink;
// previously failed tests start first under -j2 in a reused build directory. The start order is
// ctest's own ("Start N: name", printed as it launches each test).
// ctest-label: slow (real pytest / Jest / ctest runs, several cycles each)

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/cli_run.h"
#include "tests/support/daemon.h"
#include "tests/support/paths.h"
#include "tests/support/run_command.h"
#include "tests/support/runner_env.h"
#include "tests/support/temp_dir.h"
#include "tests/support/text.h"

namespace {

namespace fs = std::filesystem;
using qprio::testing::CliRun;
using qprio::testing::CommandRun;
using qprio::testing::TempDir;

constexpr std::size_t kTests = 12;

using qprio::testing::read_text_file;

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  return s;
}

class CtestIntegration : public ::testing::Test {
 protected:
  void SetUp() override { build(1); }

  // Configures and builds the fixture; another salt changes the binary (a relink) in the same tree.
  void build(int salt) {
    const CommandRun configure = qprio::testing::run_command(
        {"cmake", "-S", (qprio::testing::fixtures_dir() / "ctest_project").string(), "-B", build_dir().string(),
         "-DFIXTURE_BUILD_SALT=" + std::to_string(salt)},
        {}, {}, std::chrono::seconds(300));
    ASSERT_EQ(configure.exit_code, 0) << configure.out << configure.err;
    const CommandRun make = qprio::testing::run_command({"cmake", "--build", build_dir().string()}, {}, {},
                                                        std::chrono::seconds(600));
    ASSERT_EQ(make.exit_code, 0) << make.out << make.err;
  }

  fs::path build_dir() const { return work_.path() / "build dir"; }  // a blank in the path, too
  fs::path log() const { return work_.path() / "start.log"; }

  // ctest's own list, as the docs' line makes it (`ctest -N`, "Test #N: " removed).
  std::vector<std::string> ctest_names() {
    const CommandRun list = qprio::testing::run_command({"ctest", "--test-dir", build_dir().string(), "-N"});
    std::vector<std::string> names;
    const std::regex line(R"(^ *Test +#[0-9]+: (.*)$)");
    std::istringstream in(list.out);
    for (std::string l; std::getline(in, l);) {
      std::smatch m;
      if (std::regex_match(l, m, line)) names.push_back(m[1]);
    }
    return names;
  }

  std::string write_list(const std::vector<std::string>& names, const std::string& file) {
    std::ofstream out(work_.path() / file);
    for (const std::string& n : names) out << n << "\n";
    return (work_.path() / file).string();
  }

  // Runs ctest; returns how many tests it ran ("... tests failed out of N"), -1 when it says none.
  int ctest(std::vector<std::string> args, CommandRun* out = nullptr) {
    fs::remove(log());
    std::vector<std::string> argv = {"ctest", "--test-dir", build_dir().string()};
    argv.insert(argv.end(), args.begin(), args.end());
    const CommandRun run = qprio::testing::run_command(argv, {"FIXTURE_LOG=" + log().string()}, {},
                                                       std::chrono::seconds(300));
    if (out != nullptr) *out = run;
    // ctest's own "Start N: name" lines: the order it launched the tests in (a test's own log line
    // would race with process start-up under -j2).
    starts_.clear();
    const std::regex start_line(R"(^ *Start +[0-9]+: (.*)$)");
    std::istringstream lines(run.out);
    for (std::string l; std::getline(lines, l);) {
      std::smatch s;
      if (std::regex_match(l, s, start_line)) starts_.push_back(s[1]);
    }
    std::smatch m;
    const std::regex total(R"(tests? failed out of ([0-9]+))");
    if (std::regex_search(run.out, m, total)) return std::stoi(m[1]);
    return -1;
  }

  std::vector<std::string> started() const { return starts_; }

  CliRun qprio(const std::vector<std::string>& args, const std::vector<std::string>& env = {}) {
    return qprio::testing::run_qprio(args, {}, env, work_.path());
  }

  TempDir work_;
  std::vector<std::string> starts_;
};

TEST_F(CtestIntegration, NoOutputOfQprioRunsZeroTests) {
  const std::vector<std::string> names = ctest_names();
  ASSERT_EQ(names.size(), kTests);
  const std::string tests = write_list(names, "tests.txt");
  qprio::testing::Daemon daemon;
  const std::vector<std::string> env = {"QPRIO_SERVER=" + daemon.base_url(), "QPRIO_PROJECT=ct"};
  // One cycle of history, so the budget has durations to work with.
  ASSERT_EQ(ctest({"-j2", "--output-junit", (work_.path() / "c1.xml").string()}), static_cast<int>(kTests));
  const CliRun record = qprio({"record", "--id-format", "ctest", "--cycle", "1", (work_.path() / "c1.xml").string()}, env);
  ASSERT_EQ(record.exit_code, 0) << record.err;
  EXPECT_NE(record.out.find("recorded 12 tests (2 failures)"), std::string::npos) << record.out;

  // A budget below every test: the first test still runs, and qprio says so.
  const CliRun zero = qprio({"prioritize", "--id-format", "ctest", "--tests-from", tests, "--time-budget", "0",
                             "--format", "ctest-regex"}, env);
  ASSERT_EQ(zero.exit_code, 0) << zero.err;
  EXPECT_NE(zero.err.find("nothing fitted: the first one is taken"), std::string::npos) << zero.err;
  EXPECT_EQ(ctest({"-R", trim(zero.out)}), 1) << zero.out;

  // Every name (blanks, regex characters, byte dumps) selected by its regex: ctest runs all of them.
  const CliRun all = qprio({"prioritize", "--id-format", "ctest", "--tests-from", tests, "--time-budget", "1h",
                            "--format", "ctest-regex"}, env);
  EXPECT_EQ(ctest({"-R", trim(all.out)}), static_cast<int>(kTests)) << all.out;

  // Without --tests-from (every test qpriod knows, under their stable ids): still every test, the
  // value-parameterised ones matched with whatever bytes this build printed.
  const CliRun known = qprio({"prioritize", "--id-format", "ctest", "--format", "ctest-regex"}, env);
  EXPECT_EQ(ctest({"-R", trim(known.out)}), static_cast<int>(kTests)) << known.out << known.err;

  // No server, an empty list, a list too big for CMake's regex: a regex that really runs everything.
  const CliRun down = qprio({"prioritize", "--format", "ctest-regex", "--tests-from", tests});
  EXPECT_EQ(ctest({"-R", trim(down.out)}), static_cast<int>(kTests)) << down.out;
  const CliRun empty = qprio({"prioritize", "--format", "ctest-regex", "--tests-from", write_list({}, "empty.txt")}, env);
  EXPECT_EQ(ctest({"-R", trim(empty.out)}), static_cast<int>(kTests)) << empty.out;
  std::vector<std::string> many = names;
  for (int i = 0; i < 3000; ++i) many.push_back("Generated/Suite.AVeryLongTestNameThatIsNotInThisProject_" + std::to_string(i));
  const CliRun big = qprio({"prioritize", "--id-format", "ctest", "--format", "ctest-regex", "--tests-from",
                            write_list(many, "many.txt")}, env);
  EXPECT_NE(big.err.find("too big"), std::string::npos) << big.err;
  EXPECT_EQ(ctest({"-R", trim(big.out)}), static_cast<int>(kTests)) << big.out.substr(0, 200);

  // GoogleTest: the filter always selects something.
  const fs::path unit = build_dir() / "unit";
  const CommandRun listed = qprio::testing::run_command({unit.string(), "--gtest_list_tests"});
  std::vector<std::string> gtests;
  std::string suite;
  std::istringstream in(listed.out);
  for (std::string l; std::getline(in, l);) {
    if (l.empty()) continue;
    if (l[0] != ' ') {
      suite = l.substr(0, l.find(' '));
    } else {
      gtests.push_back(suite + l.substr(2, l.find(' ', 2) == std::string::npos ? std::string::npos : l.find(' ', 2) - 2));
    }
  }
  ASSERT_EQ(gtests.size(), 9u) << listed.out;
  const auto gtest_count = [&](const std::string& filter) {
    const CommandRun run = qprio::testing::run_command({unit.string(), "--gtest_filter=" + filter});
    std::smatch m;
    const std::regex ran(R"(\[=+\] ([0-9]+) tests? from)");
    return std::regex_search(run.out, m, ran) ? std::stoi(m[1]) : -1;
  };
  const CliRun gzero = qprio({"prioritize", "--id-format", "gtest", "--tests-from", write_list(gtests, "g.txt"),
                              "--time-budget", "0", "--format", "gtest-filter"}, env);
  EXPECT_EQ(gtest_count(trim(gzero.out)), 1) << gzero.out << gzero.err;
  const CliRun gempty = qprio({"prioritize", "--format", "gtest-filter", "--tests-from", write_list({}, "ge.txt")});
  EXPECT_EQ(gtest_count(trim(gempty.out)), 9) << gempty.out;
  const CliRun gdown = qprio({"prioritize", "--format", "gtest-filter", "--tests-from", write_list(gtests, "g2.txt")});
  EXPECT_EQ(gtest_count(trim(gdown.out)), 9) << gdown.out;
}

TEST_F(CtestIntegration, ParameterisedTestsKeepTheirHistoryAndFailedTestsStartFirstUnderJ2) {
  qprio::testing::Daemon daemon;
  const std::vector<std::string> env = {"QPRIO_SERVER=" + daemon.base_url(), "QPRIO_PROJECT=ct"};
  const fs::path cost = build_dir() / "Testing" / "Temporary" / "CTestCostData.txt";
  const auto cycle = [&](const std::string& id) {
    const std::string tests = write_list(ctest_names(), "tests-" + id + ".txt");
    const CliRun order = qprio({"prioritize", "--id-format", "ctest", "--cycle", id, "--tests-from", tests,
                                "--ctest-cost-file", cost.string()}, env);
    EXPECT_EQ(order.exit_code, 0) << order.err;
    // ctest's own failed-test section survives qprio's merge.
    const std::string merged = read_text_file(cost);
    if (id != "1") {
      const std::size_t section = merged.find("\n---\n");
      EXPECT_NE(section, std::string::npos) << merged;
      if (section != std::string::npos) {
        EXPECT_NE(merged.find("\nLogged.AlwaysFails\n", section), std::string::npos) << merged;
        EXPECT_NE(merged.find("\nalways failing script\n", section), std::string::npos) << merged;
      }
    }
    const std::string junit = (work_.path() / ("ctest-" + id + ".xml")).string();
    EXPECT_EQ(ctest({"-j2", "--output-junit", junit}), static_cast<int>(kTests));
    const std::vector<std::string> starts = started();
    const CliRun record = qprio({"record", "--id-format", "ctest", "--cycle", id, junit}, env);
    EXPECT_EQ(record.exit_code, 0) << record.err;
    return starts;
  };
  cycle("1");
  const std::vector<std::string> before = ctest_names();
  build(2);  // relink in the same build directory: the byte dumps in the names change
  const std::vector<std::string> after = ctest_names();
  ASSERT_EQ(after.size(), kTests);
  std::size_t dumps = 0, changed = 0;
  for (std::size_t i = 0; i < after.size(); ++i) {
    if (after[i].find("-byte object <") == std::string::npos) continue;
    ++dumps;
    if (after[i] != before[i]) ++changed;
  }
  EXPECT_EQ(dumps, 2u);
  EXPECT_EQ(changed, 2u) << "the fixture's relink should change the printed parameter bytes";
  // qpriod knows every test of the relinked build under the same ids.
  const CliRun known = qprio({"prioritize", "--id-format", "ctest", "--format", "json", "--tests-from",
                              write_list(after, "after.txt")}, env);
  const auto answer = nlohmann::json::parse(known.out);
  EXPECT_EQ(answer["unknown_tests"], 0) << known.out;
  const std::set<std::string> failing = {"Logged.AlwaysFails", "always failing script"};
  for (const std::string id : {"2", "3"}) {
    const std::vector<std::string> starts = cycle(id);
    ASSERT_GE(starts.size(), 2u);
    EXPECT_EQ(std::set<std::string>(starts.begin(), starts.begin() + 2), failing)
        << "cycle " << id << ": " << starts[0] << ", " << starts[1];
  }
  const auto stored = qprio::testing::get_json(daemon, "/api/v1/projects/ct/cycles/3");
  std::set<std::string> ids;
  for (const auto& r : stored["results"]) ids.insert(r["test"].get<std::string>());
  EXPECT_TRUE(ids.count("Values/Param.Positive/40-byte object #1")) << stored.dump();
  EXPECT_TRUE(ids.count("Values/Param.Positive/40-byte object #2")) << stored.dump();
  EXPECT_TRUE(ids.count("regex.chars[1]+(x)"));
  EXPECT_TRUE(ids.count("plain shell test"));
}

}  // namespace
