// Prioritize answers of a real qpriod beyond the order: "new_tests" (the unknown tests in their place
// in the order) and "shards" (POST body and GET query): exactly N shards whose union is the order (or
// its selected prefix), no test twice, each in the order's relative order, expected times within one
// longest test of each other, unknown durations counted as the median known one, the same answer
// twice, and 400 naming shards for 0, 257, -1, "x", 1.5.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "core/rl/rng.h"
#include "tests/support/api_calls.h"
#include "tests/support/daemon.h"

using nlohmann::json;
using qprio::testing::Daemon;
using qprio::testing::ok_body;
using qprio::testing::post;

namespace {

json result(const std::string& test, const std::string& verdict, double duration) {
  return {{"test", test}, {"verdict", verdict}, {"duration", duration}};
}

json ok_json(const httplib::Result& res) { return ok_body(res, 200); }

void expect_error(const httplib::Result& res, int status, const std::string& code, const std::string& mention) {
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, status) << res->body;
  const json body = json::parse(res->body);
  ASSERT_TRUE(body.contains("error")) << res->body;
  EXPECT_EQ(body["error"]["code"], code) << res->body;
  EXPECT_NE(body["error"]["message"].get<std::string>().find(mention), std::string::npos) << res->body;
}

std::string name(int i) { return std::string("t").append(std::to_string(100 + i)); }

// 60 tests with durations 0.1..30 s, 10 cycles, a few failing.
std::map<std::string, double> record_suite(httplib::Client& cli) {
  qprio::rl::Rng rng(7);
  std::map<std::string, double> durations;
  for (int i = 0; i < 60; ++i) durations[name(i)] = 0.1 + static_cast<double>(rng.below(300)) / 10.0;
  for (int c = 0; c < 10; ++c) {
    json results = json::array();
    for (const auto& [test, d] : durations) {
      const bool failed = rng.uniform() < 0.08;
      results.push_back(result(test, failed ? "failed" : "passed", d));
    }
    const json body = {{"cycle", std::string("c").append(std::to_string(c))}, {"results", results}};
    EXPECT_EQ(post(cli, "/api/v1/projects/p/cycles", body)->status, 201);
  }
  return durations;
}

// Checks the shard rules against the answer's order; returns the longest expected test.
void expect_valid_shards(const json& answer, std::size_t n, const std::map<std::string, double>& known,
                         double unknown_seconds) {
  ASSERT_TRUE(answer.contains("shards")) << answer.dump();
  ASSERT_EQ(answer["shards"].size(), n);
  std::vector<std::string> order = answer["order"];
  if (answer.contains("selected")) order.resize(answer["selected"].get<std::size_t>());
  std::map<std::string, std::size_t> position;
  for (std::size_t k = 0; k < order.size(); ++k) position[order[k]] = k;
  std::multiset<std::string> dealt;
  double low = 1e300, high = 0, longest = 0;
  for (const auto& t : order) longest = std::max(longest, known.count(t) ? known.at(t) : unknown_seconds);
  for (const auto& shard : answer["shards"]) {
    std::vector<std::size_t> positions;
    double sum = 0;
    for (const auto& t : shard["tests"]) {
      ASSERT_TRUE(position.count(t)) << t << " is not in the order";
      positions.push_back(position[t]);
      dealt.insert(t.get<std::string>());
      sum += known.count(t) ? known.at(t) : unknown_seconds;
    }
    EXPECT_TRUE(std::is_sorted(positions.begin(), positions.end())) << shard.dump();
    EXPECT_NEAR(shard["expected_seconds"].get<double>(), sum, 1e-6);
    low = std::min(low, shard["expected_seconds"].get<double>());
    high = std::max(high, shard["expected_seconds"].get<double>());
  }
  EXPECT_EQ(dealt, std::multiset<std::string>(order.begin(), order.end()));  // union is the order, none twice
  EXPECT_LE(high - low, longest + 1e-6);
}

}  // namespace

TEST(DaemonPrioritizeNewTests, NamesTheUnknownTestsInTheirPlaceInTheOrder) {
  Daemon daemon;
  auto cli = daemon.client();
  ASSERT_EQ(post(cli, "/api/v1/projects/p/cycles",
                 {{"cycle", "c1"}, {"results", {result("a", "failed", 1), result("b", "passed", 1)}}})
                ->status,
            201);
  const json answer = ok_json(post(cli, "/api/v1/projects/p/prioritize", {{"tests", {"new1", "a", "b", "new2"}}}));
  EXPECT_EQ(answer["unknown_tests"], 2);
  std::vector<std::string> expected;
  for (const auto& t : answer["order"])
    if (t == "new1" || t == "new2") expected.push_back(t);
  EXPECT_EQ(answer["new_tests"], json(expected));
  EXPECT_EQ(answer["new_tests"].size(), 2u);
  // Nothing new: an empty list, not a missing one.
  EXPECT_EQ(ok_json(post(cli, "/api/v1/projects/p/prioritize", {{"tests", {"a", "b"}}}))["new_tests"], json::array());
  // A new project: every test is new, in the order given.
  EXPECT_EQ(ok_json(post(cli, "/api/v1/projects/fresh/prioritize", {{"tests", {"z", "y"}}}))["new_tests"],
            json({"z", "y"}));
  EXPECT_EQ(ok_json(cli.Get("/api/v1/projects/p/prioritize"))["new_tests"], json::array());
}

TEST(DaemonPrioritizeShards, UnionIsTheOrderInRelativeOrderBalancedWithinOneLongestTest) {
  Daemon daemon;
  auto cli = daemon.client();
  cli.set_keep_alive(true);
  const auto known = record_suite(cli);
  std::vector<std::string> tests;
  for (const auto& [t, d] : known) tests.push_back(t);
  for (std::size_t n : {1u, 2u, 4u, 7u, 60u, 61u, 256u}) {
    const json answer = ok_json(post(cli, "/api/v1/projects/p/prioritize", {{"tests", tests}, {"shards", n}}));
    expect_valid_shards(answer, n, known, 0);
    EXPECT_EQ(answer, ok_json(post(cli, "/api/v1/projects/p/prioritize", {{"tests", tests}, {"shards", n}})));
  }
  // The first tests of the order open the shards: the likely failures are spread over the jobs.
  const json four = ok_json(post(cli, "/api/v1/projects/p/prioritize", {{"tests", tests}, {"shards", 4}}));
  for (std::size_t k = 0; k < 4; ++k) EXPECT_EQ(four["shards"][k]["tests"][0], four["order"][k]);
  // 2.0 is a count; null is no shards.
  EXPECT_EQ(ok_json(post(cli, "/api/v1/projects/p/prioritize", {{"tests", tests}, {"shards", 2.0}}))["shards"].size(), 2u);
  EXPECT_FALSE(ok_json(post(cli, "/api/v1/projects/p/prioritize", {{"tests", tests}, {"shards", nullptr}})).contains("shards"));
  EXPECT_FALSE(ok_json(post(cli, "/api/v1/projects/p/prioritize", {{"tests", tests}})).contains("shards"));
}

TEST(DaemonPrioritizeShards, WithABudgetOnlyTheSelectedPrefixIsDealt) {
  Daemon daemon;
  auto cli = daemon.client();
  const auto known = record_suite(cli);
  std::vector<std::string> tests;
  for (const auto& [t, d] : known) tests.push_back(t);
  const json answer = ok_json(
      post(cli, "/api/v1/projects/p/prioritize", {{"tests", tests}, {"shards", 3}, {"time_budget", 120}, {"cycle", "next"}}));
  ASSERT_TRUE(answer.contains("selected"));
  EXPECT_LT(answer["selected"].get<std::size_t>(), tests.size());
  expect_valid_shards(answer, 3, known, 0);
}

TEST(DaemonPrioritizeShards, UnknownDurationsCountAsTheMedianKnownDuration) {
  Daemon daemon;
  auto cli = daemon.client();
  // Known durations 1, 2, 9 s: the median is 2 s.
  ASSERT_EQ(post(cli, "/api/v1/projects/p/cycles",
                 {{"cycle", "c1"},
                  {"results", {result("a", "failed", 9), result("b", "passed", 1), result("c", "passed", 2)}}})
                ->status,
            201);
  const json answer =
      ok_json(post(cli, "/api/v1/projects/p/prioritize", {{"tests", {"a", "b", "c", "new1", "new2"}}, {"shards", 2}}));
  double total = 0;
  for (const auto& s : answer["shards"]) total += s["expected_seconds"].get<double>();
  EXPECT_DOUBLE_EQ(total, 9 + 1 + 2 + 2 + 2);
  expect_valid_shards(answer, 2, {{"a", 9}, {"b", 1}, {"c", 2}}, 2);
  // A new project has no timing at all: the split is by count.
  const json fresh = ok_json(post(cli, "/api/v1/projects/fresh/prioritize", {{"tests", {"q", "r", "s", "t", "u"}}, {"shards", 2}}));
  EXPECT_EQ(fresh["shards"][0]["tests"], json({"q", "s", "u"}));
  EXPECT_EQ(fresh["shards"][1]["tests"], json({"r", "t"}));
}

TEST(DaemonPrioritizeShards, GetTakesShardsAsAQueryParameter) {
  Daemon daemon;
  auto cli = daemon.client();
  const auto known = record_suite(cli);
  const json answer = ok_json(cli.Get("/api/v1/projects/p/prioritize?shards=4"));
  EXPECT_EQ(answer["order"].size(), known.size());
  expect_valid_shards(answer, 4, known, 0);
  expect_valid_shards(ok_json(cli.Get("/api/v1/projects/p/prioritize?shards=3&limit=10")), 3, known, 0);
  expect_valid_shards(ok_json(cli.Get("/api/v1/projects/p/prioritize?shards=5&time_budget=60&cycle=x")), 5, known, 0);
}

TEST(DaemonPrioritizeShards, BadShardsAre400NamingTheParameter) {
  Daemon daemon;
  auto cli = daemon.client();
  for (const json& bad : {json(0), json(257), json(-1), json("x"), json(1.5), json(true), json("2"), json::array()}) {
    expect_error(post(cli, "/api/v1/projects/p/prioritize", {{"tests", {"a"}}, {"shards", bad}}), 400, "invalid_request",
                 "shards");
  }
  ASSERT_EQ(post(cli, "/api/v1/projects/p/cycles", {{"cycle", "c1"}, {"results", {result("a", "passed", 1)}}})->status, 201);
  for (const std::string bad : {"0", "257", "-1", "x", "1.5", "", "4&shards=5"}) {
    expect_error(cli.Get("/api/v1/projects/p/prioritize?shards=" + bad), 400, "invalid_request", "shards");
  }
  // Nothing was served or created by the refusals.
  EXPECT_EQ(ok_json(cli.Get("/api/v1/projects"))["projects"].size(), 1u);
}
