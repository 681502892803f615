// `qprio prioritize --shards N --shard K`: with a real qpriod, the N jobs print the server's balanced
// shards (together every test exactly once) in every --format; with the server down, N invocations
// print disjoint shares of the input that cover it (a stable hash split), exit 0 and warn, and
// --strict fails; an empty share never turns into "run everything"; bad --shards/--shard are usage errors.
#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/support/cli_run.h"
#include "tests/support/daemon.h"

using nlohmann::json;
using qprio::testing::CliRun;
using qprio::testing::Daemon;

namespace {

CliRun run_cli(const std::vector<std::string>& args, const std::string& stdin_text = {}) {
  return qprio::testing::run_qprio(args, stdin_text);
}

// A loopback port bound but never listening, held for the whole run: connections are refused.
class RefusingPort {
 public:
  RefusingPort() : fd_(::socket(AF_INET, SOCK_STREAM, 0)) {
    if (fd_ < 0) throw std::runtime_error("socket() failed");
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof addr;
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
        ::getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len) != 0) {
      ::close(fd_);
      throw std::runtime_error("cannot bind a loopback port");
    }
    port_ = ntohs(addr.sin_port);
  }
  ~RefusingPort() { ::close(fd_); }
  RefusingPort(const RefusingPort&) = delete;
  RefusingPort& operator=(const RefusingPort&) = delete;
  std::string url() const { return "http://127.0.0.1:" + std::to_string(port_); }

 private:
  int fd_;
  int port_ = 0;
};

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) out.push_back(line);
  return out;
}

std::vector<std::string> suite(int n) {
  std::vector<std::string> tests;
  for (int i = 0; i < n; ++i) tests.push_back(std::string("pkg.Test").append(std::to_string(i)));
  return tests;
}

std::string joined(const std::vector<std::string>& tests) {
  std::string text;
  for (const auto& t : tests) text.append(t).append("\n");
  return text;
}

void record(Daemon& daemon, const std::vector<std::string>& tests, int cycles) {
  auto cli = daemon.client();
  for (int c = 0; c < cycles; ++c) {
    json results = json::array();
    for (std::size_t i = 0; i < tests.size(); ++i) {
      const bool failed = (i * 7 + static_cast<std::size_t>(c)) % 11 == 0;
      results.push_back({{"test", tests[i]}, {"verdict", failed ? "failed" : "passed"}, {"duration", 0.5 + static_cast<double>(i % 9)}});
    }
    const json body = {{"cycle", std::string("c").append(std::to_string(c))}, {"results", results}};
    ASSERT_EQ(cli.Post("/api/v1/projects/demo/cycles", body.dump(), "application/json")->status, 201);
  }
}

}  // namespace

TEST(PrioritizeShards, JobsPrintTheServersShardsAndTogetherRunEveryTestOnce) {
  Daemon daemon;
  const auto tests = suite(40);
  record(daemon, tests, 5);
  auto cli = daemon.client();
  const json answer = json::parse(
      cli.Post("/api/v1/projects/demo/prioritize", json({{"tests", tests}, {"shards", 3}}).dump(), "application/json")->body);
  std::multiset<std::string> all;
  for (int k = 1; k <= 3; ++k) {
    const CliRun run = run_cli({"prioritize", "--server", daemon.base_url(), "--project", "demo", "--tests-from", "-",
                              "--shards", "3", "--shard", std::to_string(k)},
                             joined(tests));
    ASSERT_EQ(run.exit_code, 0) << run.err;
    EXPECT_EQ(run.err, "");
    const auto mine = lines_of(run.out);
    EXPECT_EQ(json(mine), answer["shards"][k - 1]["tests"]);
    all.insert(mine.begin(), mine.end());
  }
  EXPECT_EQ(all, std::multiset<std::string>(tests.begin(), tests.end()));

  // json: this job's share as "order", with its place and expected time.
  const CliRun json_run = run_cli({"prioritize", "--server", daemon.base_url(), "--project", "demo", "--tests-from", "-",
                                 "--shards", "3", "--shard", "2", "--format", "json"},
                                joined(tests));
  ASSERT_EQ(json_run.exit_code, 0) << json_run.err;
  const json printed = json::parse(json_run.out);
  EXPECT_EQ(printed["order"], answer["shards"][1]["tests"]);
  EXPECT_EQ(printed["shard"]["index"], 2);
  EXPECT_EQ(printed["shard"]["of"], 3);
  EXPECT_DOUBLE_EQ(printed["shard"]["expected_seconds"].get<double>(), answer["shards"][1]["expected_seconds"].get<double>());
  EXPECT_FALSE(printed.contains("shards"));

  // gtest-filter and ctest-regex select exactly the share.
  const CliRun filter = run_cli({"prioritize", "--server", daemon.base_url(), "--project", "demo", "--tests-from", "-",
                               "--shards", "3", "--shard", "3", "--format", "gtest-filter"},
                              joined(tests));
  ASSERT_EQ(filter.exit_code, 0) << filter.err;
  std::string expected_filter;
  for (const auto& t : answer["shards"][2]["tests"]) expected_filter.append(expected_filter.empty() ? "" : ":").append(t.get<std::string>());
  EXPECT_EQ(filter.out, expected_filter + "\n");

  // Without a list: the project's known tests are dealt out.
  std::multiset<std::string> known;
  for (int k = 1; k <= 2; ++k) {
    const CliRun run = run_cli({"prioritize", "--server", daemon.base_url(), "--project", "demo", "--shards", "2",
                              "--shard", std::to_string(k)});
    ASSERT_EQ(run.exit_code, 0) << run.err;
    for (const auto& t : lines_of(run.out)) known.insert(t);
  }
  EXPECT_EQ(known, std::multiset<std::string>(tests.begin(), tests.end()));
}

TEST(PrioritizeShards, WithATimeBudgetEachJobGetsAboutTheBudget) {
  Daemon daemon;
  const auto tests = suite(40);
  record(daemon, tests, 3);
  double total_expected = 0;
  std::size_t printed = 0;
  for (int k = 1; k <= 2; ++k) {
    const CliRun run = run_cli({"prioritize", "--server", daemon.base_url(), "--project", "demo", "--tests-from", "-",
                              "--shards", "2", "--shard", std::to_string(k), "--time-budget", "30s", "--format", "json"},
                             joined(tests));
    ASSERT_EQ(run.exit_code, 0) << run.err;
    const json answer = json::parse(run.out);
    total_expected += answer["shard"]["expected_seconds"].get<double>();
    printed += answer["order"].size();
    // Within one test (at most 8.5 s here) of the job's 30 s.
    EXPECT_LE(answer["shard"]["expected_seconds"].get<double>(), 30 + 8.5) << run.out;
  }
  EXPECT_LE(total_expected, 60.0);
  EXPECT_GT(printed, 0u);
  EXPECT_LT(printed, tests.size());
}

TEST(PrioritizeShards, ServerDownSharesAreDisjointCoverTheInputAndWarn) {
  const RefusingPort down;
  const auto tests = suite(200);
  for (const std::string format : {"lines", "json"}) {
    std::multiset<std::string> all;
    for (int k = 1; k <= 4; ++k) {
      const CliRun run = run_cli({"prioritize", "--server", down.url(), "--project", "demo", "--tests-from", "-",
                                "--shards", "4", "--shard", std::to_string(k), "--format", format},
                               joined(tests));
      ASSERT_EQ(run.exit_code, 0) << run.err;
      EXPECT_NE(run.err.find("warning"), std::string::npos) << run.err;
      EXPECT_NE(run.err.find("shard " + std::to_string(k) + " of 4"), std::string::npos) << run.err;
      std::vector<std::string> mine;
      if (format == "json") {
        const json answer = json::parse(run.out);
        EXPECT_EQ(answer["fallback"], true);
        EXPECT_EQ(answer["shard"]["index"], k);
        mine = answer["order"].get<std::vector<std::string>>();
      } else {
        mine = lines_of(run.out);
      }
      EXPECT_GT(mine.size(), 20u);  // a fair share, not everything in one job
      // In the input's order.
      std::vector<std::size_t> positions;
      for (const auto& t : mine) positions.push_back(static_cast<std::size_t>(std::find(tests.begin(), tests.end(), t) - tests.begin()));
      EXPECT_TRUE(std::is_sorted(positions.begin(), positions.end()));
      all.insert(mine.begin(), mine.end());
    }
    EXPECT_EQ(all, std::multiset<std::string>(tests.begin(), tests.end())) << format;
  }
  // The split depends on the ids only: a reversed list gives each job the same tests.
  auto reversed = tests;
  std::reverse(reversed.begin(), reversed.end());
  const CliRun a = run_cli({"prioritize", "--server", down.url(), "--project", "demo", "--tests-from", "-", "--shards", "4", "--shard", "3"}, joined(tests));
  const CliRun b = run_cli({"prioritize", "--server", down.url(), "--project", "demo", "--tests-from", "-", "--shards", "4", "--shard", "3"}, joined(reversed));
  auto sa = lines_of(a.out), sb = lines_of(b.out);
  std::sort(sa.begin(), sa.end());
  std::sort(sb.begin(), sb.end());
  EXPECT_EQ(sa, sb);

  const CliRun strict = run_cli({"prioritize", "--strict", "--server", down.url(), "--project", "demo", "--tests-from", "-",
                               "--shards", "4", "--shard", "1"},
                              joined(tests));
  EXPECT_EQ(strict.exit_code, 1);
  EXPECT_EQ(strict.out, "");
  EXPECT_NE(strict.err.find("error"), std::string::npos);
}

TEST(PrioritizeShards, AnEmptyShareSelectsNothingRatherThanEverything) {
  const RefusingPort down;
  // Two tests, eight jobs: most shares are empty.
  int empty_filters = 0, empty_regexes = 0;
  for (int k = 1; k <= 8; ++k) {
    const CliRun filter = run_cli({"prioritize", "--server", down.url(), "--project", "demo", "--tests-from", "-", "--shards",
                                 "8", "--shard", std::to_string(k), "--format", "gtest-filter"},
                                "a.one\nb.two\n");
    ASSERT_EQ(filter.exit_code, 0);
    EXPECT_NE(filter.out, "*\n");
    empty_filters += filter.out == "-*\n";
    const CliRun regex = run_cli({"prioritize", "--server", down.url(), "--project", "demo", "--tests-from", "-", "--shards",
                                "8", "--shard", std::to_string(k), "--format", "ctest-regex"},
                               "a.one\nb.two\n");
    EXPECT_NE(regex.out, ".\n");
    empty_regexes += regex.out == "^$\n";
  }
  EXPECT_GE(empty_filters, 6);
  EXPECT_EQ(empty_filters, empty_regexes);
}

TEST(PrioritizeShards, BadShardOptionsAreUsageErrors) {
  EXPECT_EQ(run_cli({"prioritize", "--shards", "4"}).exit_code, 2);
  EXPECT_EQ(run_cli({"prioritize", "--shard", "1"}).exit_code, 2);
  EXPECT_EQ(run_cli({"prioritize", "--shards", "3", "--shard", "4"}).exit_code, 2);
  EXPECT_EQ(run_cli({"prioritize", "--shards", "0", "--shard", "1"}).exit_code, 2);
  EXPECT_EQ(run_cli({"prioritize", "--shards", "257", "--shard", "1"}).exit_code, 2);
  EXPECT_EQ(run_cli({"prioritize", "--shards", "x", "--shard", "1"}).exit_code, 2);
  EXPECT_EQ(run_cli({"prioritize", "--shards", "2", "--shard", "0"}).exit_code, 2);
  const CliRun run = run_cli({"prioritize", "--shards", "3", "--shard", "4"});
  EXPECT_NE(run.err.find("--shard"), std::string::npos) << run.err;
}
