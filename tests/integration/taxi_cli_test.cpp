// `qprio taxi` as a user runs it: the real binary, its exit status, stdout and stderr.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tests/support/paths.h"

extern char** environ;

namespace {

struct CliRun {
  int status = -1;
  std::string out;
  std::string err;
};

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Runs `qprio <args>` with stdout and stderr sent to files (so stderr is not a terminal).
CliRun run_qprio(const std::vector<std::string>& args) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("qprio_taxi_cli_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string out_path = (dir / "out").string();
  const std::string err_path = (dir / "err").string();
  const std::string binary = qprio::testing::qprio_binary().string();

  std::vector<std::string> storage{binary};
  storage.insert(storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& s : storage) argv.push_back(s.data());
  argv.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, binary.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  CliRun run;
  if (rc != 0) {
    ADD_FAILURE() << "cannot start " << binary;
    return run;
  }
  int wstatus = 0;
  waitpid(pid, &wstatus, 0);
  run.status = WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : -1;
  run.out = slurp(out_path);
  run.err = slurp(err_path);
  std::filesystem::remove_all(dir);
  return run;
}

std::size_t line_count(const std::string& text) {
  std::size_t n = 0;
  for (char c : text) n += c == '\n';
  return n;
}

TEST(TaxiCli, JsonPrintsExactlyOneObjectWithTheDocumentedSchema) {
  const CliRun r = run_qprio({"taxi", "--json", "--seed", "3"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, "");  // no progress when stderr is not a terminal
  EXPECT_EQ(line_count(r.out), 1u);
  const nlohmann::json j = nlohmann::json::parse(r.out);  // throws on trailing garbage
  ASSERT_TRUE(j.is_object());

  const std::set<std::string> numbers = {"success_rate",    "mean_steps",        "optimal_mean_steps",
                                         "optimal_fraction", "mean_return",      "eval_success_rate",
                                         "eval_mean_steps", "train_seconds",     "train_steps_per_second"};
  const std::set<std::string> integers = {"episodes", "eval_episodes", "train_steps"};
  std::set<std::string> keys;
  for (const auto& [key, value] : j.items()) keys.insert(key);
  std::set<std::string> expected = numbers;
  expected.insert(integers.begin(), integers.end());
  expected.insert("learning_curve");
  expected.insert("hyperparameters");
  EXPECT_EQ(keys, expected);
  for (const auto& k : numbers) EXPECT_TRUE(j.at(k).is_number()) << k;
  for (const auto& k : integers) EXPECT_TRUE(j.at(k).is_number_unsigned()) << k;

  EXPECT_EQ(j.at("episodes"), 10000);
  EXPECT_EQ(j.at("eval_episodes"), 100);
  EXPECT_EQ(j.at("success_rate"), 1.0);
  EXPECT_GE(j.at("optimal_fraction").get<double>(), 0.99);
  EXPECT_EQ(j.at("optimal_mean_steps"), 13.07);
  EXPECT_GT(j.at("train_steps").get<double>(), 0);

  const auto& curve = j.at("learning_curve");
  ASSERT_TRUE(curve.is_array());
  EXPECT_EQ(curve.size(), 50u);
  for (const auto& pt : curve) {
    std::set<std::string> pt_keys;
    for (const auto& [key, value] : pt.items()) {
      pt_keys.insert(key);
      EXPECT_TRUE(value.is_number()) << key;
    }
    EXPECT_EQ(pt_keys, (std::set<std::string>{"episode", "mean_return", "mean_steps", "epsilon"}));
  }

  const nlohmann::json expected_hyper = {{"episodes", 10000},   {"alpha", 0.9},      {"gamma", 0.95},
                                         {"epsilon", 1.0},      {"epsilon_decay", 0.9995},
                                         {"epsilon_min", 0.01}, {"max_steps", 100},  {"eval_episodes", 100},
                                         {"seed", 3}};
  EXPECT_EQ(j.at("hyperparameters"), expected_hyper);
}

TEST(TaxiCli, EveryFlagReachesTheHyperparameters) {
  const CliRun r = run_qprio({"taxi", "--json", "--episodes", "300", "--alpha", "0.5", "--gamma", "0.9", "--epsilon",
                           "0.7", "--epsilon-decay", "0.99", "--epsilon-min", "0.05", "--max-steps", "60",
                           "--eval-episodes", "12", "--seed", "8"});
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  const nlohmann::json expected_hyper = {{"episodes", 300},     {"alpha", 0.5},     {"gamma", 0.9},
                                         {"epsilon", 0.7},      {"epsilon_decay", 0.99},
                                         {"epsilon_min", 0.05}, {"max_steps", 60},  {"eval_episodes", 12},
                                         {"seed", 8}};
  EXPECT_EQ(j.at("hyperparameters"), expected_hyper);
  EXPECT_EQ(j.at("episodes"), 300);
  EXPECT_EQ(j.at("eval_episodes"), 12);
}

TEST(TaxiCli, SameSeedSameJsonApartFromTiming) {
  auto strip = [](const std::string& out) {
    nlohmann::json j = nlohmann::json::parse(out);
    j.erase("train_seconds");
    j.erase("train_steps_per_second");
    return j;
  };
  const CliRun a = run_qprio({"taxi", "--json", "--episodes", "2000", "--seed", "11"});
  const CliRun b = run_qprio({"taxi", "--json", "--episodes", "2000", "--seed", "11"});
  ASSERT_EQ(a.status, 0);
  ASSERT_EQ(b.status, 0);
  EXPECT_EQ(strip(a.out), strip(b.out));
}

TEST(TaxiCli, TextReportIsShortAndReadable) {
  const CliRun r = run_qprio({"taxi", "--episodes", "2000"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_NE(r.out.find("Taxi-v3"), std::string::npos);
  EXPECT_NE(r.out.find("success"), std::string::npos);
  EXPECT_NE(r.out.find("optimal 13.07"), std::string::npos);
  EXPECT_NE(r.out.find("steps/s"), std::string::npos);
  EXPECT_LE(line_count(r.out), 10u);
  EXPECT_FALSE(nlohmann::json::accept(r.out));
}

// A bad argument: what must appear in the one-line message.
struct BadArgs {
  std::vector<std::string> args;
  std::vector<std::string> message_parts;
};

TEST(TaxiCli, BadArgumentsExitTwoWithOneLineNamingTheArgumentAndRange) {
  const std::vector<BadArgs> cases = {
      {{"--episodes", "0"}, {"--episodes", "[1, 10000000]"}},
      {{"--episodes", "10000001"}, {"--episodes", "[1, 10000000]"}},
      {{"--episodes=-5"}, {"--episodes", "[1, 10000000]"}},
      {{"--episodes", "ten"}, {"--episodes", "[1, 10000000]", "ten"}},
      {{"--episodes", "2.5"}, {"--episodes", "integer"}},
      {{"--alpha", "0"}, {"--alpha", "(0, 1]"}},
      {{"--alpha", "1.5"}, {"--alpha", "(0, 1]"}},
      {{"--alpha", "abc"}, {"--alpha", "(0, 1]"}},
      {{"--gamma", "-0.1"}, {"--gamma", "[0, 1]"}},
      {{"--gamma", "1.01"}, {"--gamma", "[0, 1]"}},
      {{"--epsilon", "2"}, {"--epsilon", "[0, 1]"}},
      {{"--epsilon-min", "-1"}, {"--epsilon-min", "[0, 1]"}},
      {{"--epsilon-decay", "0"}, {"--epsilon-decay", "(0, 1]"}},
      {{"--epsilon-decay", "1.0001"}, {"--epsilon-decay", "(0, 1]"}},
      {{"--max-steps", "0"}, {"--max-steps", "[1, 100000]"}},
      {{"--eval-episodes", "0"}, {"--eval-episodes", "[1, 1000000]"}},
      {{"--seed", "-1"}, {"--seed", "[0, 9007199254740991]"}},
      {{"--seed", "x"}, {"--seed"}},
      {{"--alpha", "nan"}, {"--alpha", "(0, 1]"}},
      {{"--no-such-flag"}, {"--no-such-flag"}},
      {{"--episodes"}, {"--episodes"}},
  };
  for (const BadArgs& c : cases) {
    std::vector<std::string> args = {"taxi", "--json"};
    args.insert(args.end(), c.args.begin(), c.args.end());
    const CliRun r = run_qprio(args);
    std::string shown;
    for (const auto& a : c.args) shown += a + " ";
    EXPECT_EQ(r.status, 2) << shown << r.err;
    EXPECT_EQ(r.out, "") << shown;
    EXPECT_EQ(line_count(r.err), 1u) << shown << r.err;
    EXPECT_EQ(r.err.rfind("qprio: ", 0), 0u) << shown << r.err;
    for (const auto& part : c.message_parts) EXPECT_NE(r.err.find(part), std::string::npos) << shown << r.err;
  }
}

}  // namespace
