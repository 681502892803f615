// The real `qprio replay` binary: JSON schema, per-cycle lines, the table, and exit 2 on bad input.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "tests/support/paths.h"

namespace {

namespace fs = std::filesystem;

struct CliRun {
  int status = -1;
  std::string out, err;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string quoted(const fs::path& p) {
  std::string s = "'";  // built by appending: GCC 12 misreports `"'" + str` under -Werror=restrict
  s += p.string();
  s += '\'';
  return s;
}

class ReplayCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("qprio_replay_cli_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  CliRun qprio(const std::string& args) {
    const fs::path out = dir_ / "stdout", err = dir_ / "stderr";
    const std::string cmd = quoted(qprio::testing::qprio_binary()) + " " + args + " >" + quoted(out) + " 2>" +
                            quoted(err) + " </dev/null";
    const int raw = std::system(cmd.c_str());
    CliRun r;
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    r.out = slurp(out);
    r.err = slurp(err);
    return r;
  }

  static fs::path fixture(const char* name) { return qprio::testing::fixtures_dir() / "replay" / name; }

  fs::path dir_;
};

TEST_F(ReplayCli, JsonSummaryHasTheDocumentedSchema) {
  const CliRun r = qprio("replay --input " + quoted(fixture("qprio_small.csv")) + " --json --seed 5");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);  // exactly one object
  EXPECT_EQ(j.at("cycles"), 3);
  EXPECT_EQ(j.at("cycles_with_failures"), 2);
  EXPECT_EQ(j.at("tests"), 4);
  EXPECT_EQ(j.at("rows"), 9);
  EXPECT_EQ(j.at("merged_rows"), 8);
  EXPECT_TRUE(j.at("seconds").is_number());
  for (const char* key : {"train_ms_per_cycle", "rank_ms_per_cycle"}) {
    EXPECT_TRUE(j.at(key).at("median").is_number()) << key;
    EXPECT_TRUE(j.at(key).at("p99").is_number()) << key;
  }
  for (const char* ranker : {"agent", "optimal", "random", "last_failure_first", "shortest_first"})
    for (const char* metric : {"apfd", "apfdc", "nrpa", "nrpa6"}) EXPECT_TRUE(j.at(ranker).contains(metric)) << ranker;
  EXPECT_EQ(j.at("optimal").at("nrpa"), 1.0);
  EXPECT_NEAR(j.at("last_failure_first").at("apfd").get<double>(), (0.25 + 1.0 / 3) / 2, 1e-12);
  EXPECT_TRUE(r.err.empty()) << r.err;  // stderr is not a terminal: no progress bar
}

TEST_F(ReplayCli, PerCycleWritesOneJsonLinePerCycle) {
  const fs::path lines = dir_ / "cycles.jsonl";
  const CliRun r = qprio("replay --input " + quoted(fixture("retecs_small.csv")) + " --json --per-cycle " + quoted(lines));
  ASSERT_EQ(r.status, 0) << r.err;
  std::istringstream in(slurp(lines));
  std::string line;
  std::vector<nlohmann::json> cycles;
  while (std::getline(in, line)) cycles.push_back(nlohmann::json::parse(line));
  ASSERT_EQ(cycles.size(), 3u);
  EXPECT_EQ(cycles[0].at("cycle"), "1");
  EXPECT_EQ(cycles[0].at("tests"), 3);
  EXPECT_EQ(cycles[0].at("failures"), 1);
  EXPECT_EQ(cycles[1].at("tests"), 3);  // 102 ran twice in cycle 2 and merges
  EXPECT_EQ(cycles[1].at("failures"), 1);
  for (const auto& c : cycles)
    for (const char* ranker : {"agent", "optimal", "random", "last_failure_first", "shortest_first"})
      for (const char* metric : {"apfd", "apfdc", "nrpa", "nrpa6"}) EXPECT_TRUE(c.at(ranker).contains(metric));
}

TEST_F(ReplayCli, SameSeedSameJsonScores) {
  const std::string args = "replay --input " + quoted(fixture("retecs_additional.csv")) + " --json --seed 11";
  const CliRun a = qprio(args), b = qprio(args);
  ASSERT_EQ(a.status, 0);
  ASSERT_EQ(b.status, 0);
  auto ja = nlohmann::json::parse(a.out), jb = nlohmann::json::parse(b.out);
  for (const char* ranker : {"agent", "optimal", "random", "last_failure_first", "shortest_first"})
    EXPECT_EQ(ja.at(ranker), jb.at(ranker)) << ranker;
  EXPECT_EQ(ja.at("format"), "retecs");
}

TEST_F(ReplayCli, TableWithoutJson) {
  const CliRun r = qprio("replay --input " + quoted(fixture("tp_rl_small.csv")));
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* word : {"format tp_rl", "3 cycles", "agent", "optimal", "random", "last_failure_first",
                           "shortest_first", "APFDc", "NRPA6"})
    EXPECT_NE(r.out.find(word), std::string::npos) << word << "\n" << r.out;
}

TEST_F(ReplayCli, MalformedFileExitsTwoWithTheLineAndNoSummary) {
  const fs::path lines = dir_ / "cycles.jsonl";
  const CliRun r = qprio("replay --input " + quoted(fixture("tp_rl_wrong_column_count.csv")) + " --json --per-cycle " +
                      quoted(lines));
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_NE(r.err.find("line 4: wrong column count"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(lines));
}

TEST_F(ReplayCli, MalformedFileOfEachFormatExitsTwo) {
  for (const char* name : {"tp_rl_non_number.csv", "retecs_unknown_verdict.csv", "qprio_negative_duration.csv",
                           "qprio_unknown_verdict.csv", "empty.csv", "unknown_header.csv"}) {
    const CliRun r = qprio("replay --input " + quoted(fixture(name)) + " --json");
    EXPECT_EQ(r.status, 2) << name;
    EXPECT_TRUE(r.out.empty()) << name;
    EXPECT_NE(r.err.find("line "), std::string::npos) << name << ": " << r.err;
  }
}

TEST_F(ReplayCli, ExplicitFormatIsObeyed) {
  const CliRun r = qprio("replay --input " + quoted(fixture("qprio_small.csv")) + " --format tp_rl --json");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("the tp_rl format needs a column 'test_class_name'"), std::string::npos) << r.err;
}

TEST_F(ReplayCli, MissingFileAndBadFlagsExitTwo) {
  const CliRun missing = qprio("replay --input " + quoted(dir_ / "nope.csv"));
  EXPECT_NE(missing.err.find("nope.csv: no such file"), std::string::npos) << missing.err;
  EXPECT_EQ(qprio("replay --input " + quoted(dir_ / "nope.csv")).status, 2);
  EXPECT_EQ(qprio("replay --input " + quoted(fixture("qprio_small.csv")) + " --format xml").status, 2);
  EXPECT_EQ(qprio("replay --json").status, 2);
  EXPECT_EQ(qprio("replay --input " + quoted(fixture("qprio_small.csv")) + " --seed minus").status, 2);
  EXPECT_EQ(qprio("replay --input " + quoted(fixture("qprio_small.csv")) + " --seed -3").status, 2);
  EXPECT_EQ(qprio("replay --input " + quoted(fixture("qprio_small.csv")) + " --seed 9007199254740992").status, 2);
  EXPECT_EQ(qprio("replay --input " + quoted(fixture("qprio_small.csv")) + " --seed 9007199254740991 --json").status, 0);
}

TEST_F(ReplayCli, SubsetAddsItsKeysToEveryRankerForEveryFormat) {
  const fs::path jsonl = dir_ / "small.jsonl";
  std::ofstream(jsonl) << R"({"cycle": "j1", "changed_files": ["src/a.c"], "results": [{"test": "a", "verdict": "passed", "duration": 1.0}, {"test": "b", "verdict": "failed", "duration": 2.0}]})"
                       << "\n"
                       << R"({"cycle": "j2", "changed_files": [], "results": [{"test": "a", "verdict": "failed", "duration": 1.0}, {"test": "b", "verdict": "passed", "duration": 2.0}]})"
                       << "\n";
  for (const fs::path& input : {fixture("qprio_small.csv"), fixture("retecs_small.csv"), fixture("tp_rl_small.csv"), jsonl}) {
    const CliRun r = qprio("replay --input " + quoted(input) + " --json --subset 20% --full-every 2");
    ASSERT_EQ(r.status, 0) << input << ": " << r.err;
    const nlohmann::json j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j.at("subset").at("mode"), "share") << input;
    EXPECT_DOUBLE_EQ(j.at("subset").at("share").get<double>(), 0.2) << input;
    EXPECT_EQ(j.at("subset").at("full_every"), 2) << input;
    for (const char* ranker : {"agent", "latest_failure", "optimal", "random", "smith_rule"})
      for (const char* key : {"subset_caught", "subset_missed_failures", "subset_cycles_to_find", "subset_time_saved"})
        EXPECT_TRUE(j.at(ranker).contains(key)) << input << " " << ranker << " " << key;
    EXPECT_TRUE(j.at("agent").contains("apfdc")) << input;  // the full replay's figures stay
  }
}

TEST_F(ReplayCli, WithoutSubsetNoSubsetKeys) {
  const CliRun r = qprio("replay --input " + quoted(fixture("qprio_small.csv")) + " --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j.contains("subset"));
  EXPECT_FALSE(j.at("agent").contains("subset_caught"));
}

TEST_F(ReplayCli, ConfidenceTableShowsTheChosenShare) {
  const CliRun r = qprio("replay --input " + quoted(fixture("retecs_additional.csv")) + " --confidence 90%");
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* word : {"subset: confidence 90%", "caught", "to-find", "min-win", "latest_failure"})
    EXPECT_NE(r.out.find(word), std::string::npos) << word << "\n" << r.out;
  const CliRun j = qprio("replay --input " + quoted(fixture("retecs_additional.csv")) + " --confidence 0.9 --json");
  ASSERT_EQ(j.status, 0) << j.err;
  const nlohmann::json out = nlohmann::json::parse(j.out);
  EXPECT_EQ(out.at("subset").at("mode"), "confidence");
  EXPECT_EQ(out.at("subset").at("confidence_cycles"), 50);
}

TEST_F(ReplayCli, SubsetOverOneHundredPercentExitsTwoNamingTheFlag) {
  const CliRun r = qprio("replay --input " + quoted(fixture("qprio_small.csv")) + " --subset 120%");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_NE(r.err.find("--subset must be a share in (0%, 100%]"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("'120%'"), std::string::npos) << r.err;
}

TEST_F(ReplayCli, SubsetWithConfidenceExitsTwoNamingBoth) {
  const CliRun r = qprio("replay --input " + quoted(fixture("qprio_small.csv")) + " --subset 20% --confidence 90%");
  EXPECT_EQ(r.status, 2);
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_NE(r.err.find("--subset and --confidence exclude each other"), std::string::npos) << r.err;
}

TEST_F(ReplayCli, MalformedSubsetFlagsExitTwoNamingTheFlag) {
  const std::string input = "replay --input " + quoted(fixture("qprio_small.csv"));
  const std::vector<std::pair<std::string, std::string>> cases = {
      {" --subset 0%", "--subset must be"},       {" --subset 1.5", "--subset must be"},
      {" --subset twenty", "--subset must be"},   {" --subset 20%%", "--subset must be"},
      {" --confidence 0", "--confidence must be"}, {" --confidence 101%", "--confidence must be"},
      {" --confidence nan", "--confidence must be"},
      {" --full-every 10", "--full-every needs --subset or --confidence"},
      {" --subset 20% --full-every -1", "--full-every must be an integer"},
      {" --subset 20% --full-every 100001", "--full-every must be an integer"},
      {" --subset 20% --full-every x", "--full-every must be an integer"}};
  for (const auto& [flags, message] : cases) {
    const CliRun r = qprio(input + flags);
    EXPECT_EQ(r.status, 2) << flags;
    EXPECT_TRUE(r.out.empty()) << flags << ": " << r.out;
    EXPECT_NE(r.err.find(message), std::string::npos) << flags << ": " << r.err;
  }
  EXPECT_EQ(qprio(input + " --subset 100% --full-every 0 --json").status, 0);
  EXPECT_EQ(qprio(input + " --subset 1 --json").status, 0);
}

}  // namespace
