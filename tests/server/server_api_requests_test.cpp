// Typed requests: parse_cycle_request, parse_prioritize_request, parse_prioritize_query, parse_evaluation_limit, content_hash stability.
#include <gtest/gtest.h>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <limits>
#include <set>
#include <string>

#include "server/http/api_error.h"
#include "tests/support/server_fixture.h"
#include "server/http/api_requests.h"

namespace qprio::server {
namespace {

using nlohmann::json;
using tcp::Verdict;

using qprio::testing::api_error_of;

// Expects a 400 whose message contains `needle` (the field it names).
template <typename Fn>
void expect_refusal(Fn&& fn, const std::string& needle) {
  const ApiError e = api_error_of(fn);
  EXPECT_EQ(e.status(), 400);
  EXPECT_EQ(e.code(), "invalid_request");
  EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << "message: " << e.what() << "\nwanted: " << needle;
}

json valid_cycle() {
  return json::parse(R"({"cycle":"c1","results":[
      {"test":"a","verdict":"passed","duration":1.5},
      {"test":"b","verdict":"failed","duration":0,"flaky":true,"features":{"loc":12,"churn":0.5}},
      {"test":"c","verdict":"error","duration":2,"flaky":null,"features":null},
      {"test":"d","verdict":"skipped","duration":0}]})");
}

tcp::TestResult result(std::string test, Verdict verdict, double duration) {
  tcp::TestResult r;
  r.test = std::move(test);
  r.verdict = verdict;
  r.duration = duration;
  return r;
}

// ---- parse_cycle_request ----

TEST(ParseCycleRequest, ReadsEveryField) {
  const CycleRequest r = parse_cycle_request(valid_cycle());
  EXPECT_EQ(r.cycle, "c1");
  ASSERT_EQ(r.results.size(), 4u);
  EXPECT_EQ(r.results[0].test, "a");
  EXPECT_EQ(r.results[0].verdict, Verdict::passed);
  EXPECT_DOUBLE_EQ(r.results[0].duration, 1.5);
  EXPECT_FALSE(r.results[0].flaky);
  EXPECT_EQ(r.results[1].verdict, Verdict::failed);
  EXPECT_TRUE(r.results[1].flaky);
  ASSERT_EQ(r.results[1].features.size(), 2u);
  EXPECT_EQ(r.results[2].verdict, Verdict::error);
  EXPECT_FALSE(r.results[2].flaky);
  EXPECT_TRUE(r.results[2].features.empty());
  EXPECT_EQ(r.results[3].verdict, Verdict::skipped);
  EXPECT_EQ(r.content_hash, content_hash(r.cycle, r.results));
  EXPECT_EQ(r.content_hash.size(), 32u);
}

TEST(ParseCycleRequest, AnEmptyResultListIsAccepted) {
  EXPECT_TRUE(parse_cycle_request(json::parse(R"({"cycle":"c","results":[]})")).results.empty());
}

TEST(ParseCycleRequest, ExtraFieldsAreIgnored) {
  auto body = valid_cycle();
  body["commit"] = "abc";
  body["results"][0]["classname"] = "x";
  EXPECT_EQ(parse_cycle_request(body).results.size(), 4u);
}

TEST(ParseCycleRequest, ANonObjectBodyIsRefused) {
  expect_refusal([] { parse_cycle_request(json::array()); }, "the request body must be a JSON object");
  expect_refusal([] { parse_cycle_request(json("x")); }, "must be a JSON object");
}

TEST(ParseCycleRequest, MissingFieldsAreNamed) {
  expect_refusal([] { parse_cycle_request(json::parse(R"({"results":[]})")); }, "cycle is required");
  expect_refusal([] { parse_cycle_request(json::parse(R"({"cycle":"c"})")); }, "results is required");
  expect_refusal([] { parse_cycle_request(json::parse(R"({"cycle":"c","results":[{"verdict":"passed","duration":1}]})")); },
                 "results[0].test is required");
  expect_refusal(
      [] { parse_cycle_request(json::parse(R"({"cycle":"c","results":[{"test":"a","verdict":"passed","duration":1},{"test":"b","duration":1}]})")); },
      "results[1].verdict is required");
  expect_refusal([] { parse_cycle_request(json::parse(R"({"cycle":"c","results":[{"test":"a","verdict":"passed"}]})")); },
                 "results[0].duration is required");
}

TEST(ParseCycleRequest, WrongTypesAreNamed) {
  expect_refusal([] { parse_cycle_request(json::parse(R"({"cycle":1,"results":[]})")); }, "cycle must be a string");
  expect_refusal([] { parse_cycle_request(json::parse(R"({"cycle":"c","results":{}})")); }, "results must be an array");
  expect_refusal([] { parse_cycle_request(json::parse(R"({"cycle":"c","results":[1]})")); }, "results[0] must be an object");
  expect_refusal([] { parse_cycle_request(json::parse(R"({"cycle":"c","results":[{"test":5,"verdict":"passed","duration":1}]})")); },
                 "results[0].test must be a string");
  expect_refusal(
      [] { parse_cycle_request(json::parse(R"({"cycle":"c","results":[{"test":"a","verdict":"passed","duration":"1"}]})")); },
      "results[0].duration must be a number of seconds");
  expect_refusal(
      [] { parse_cycle_request(json::parse(R"({"cycle":"c","results":[{"test":"a","verdict":"passed","duration":1,"flaky":"yes"}]})")); },
      "results[0].flaky must be a boolean");
  expect_refusal(
      [] { parse_cycle_request(json::parse(R"({"cycle":"c","results":[{"test":"a","verdict":"passed","duration":1,"features":[1]}]})")); },
      "results[0].features must be an object of numbers");
  expect_refusal(
      [] { parse_cycle_request(json::parse(R"({"cycle":"c","results":[{"test":"a","verdict":"passed","duration":1,"features":{"loc":"x"}}]})")); },
      "results[0].features.loc must be a finite number");
}

TEST(ParseCycleRequest, BadVerdictIsRefused) {
  for (const char* verdict : {R"("PASSED")", R"("pass")", R"("")", "1", "null", "true"}) {
    SCOPED_TRACE(verdict);
    const json body = json::parse(std::string(R"({"cycle":"c","results":[{"test":"a","duration":1,"verdict":)") + verdict + "}]}");
    expect_refusal([&] { parse_cycle_request(body); }, "results[0].verdict must be one of passed, failed, error, skipped");
  }
}

TEST(ParseCycleRequest, NegativeNanAndInfiniteDurationsAreRefused) {
  for (const double bad : {-1.0, -1e-9, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    SCOPED_TRACE(bad);
    auto body = valid_cycle();
    body["results"][2]["duration"] = bad;
    expect_refusal([&] { parse_cycle_request(body); }, "results[2].duration must be finite and >= 0");
  }
}

TEST(ParseCycleRequest, NonFiniteFeatureValuesAreRefused) {
  auto body = valid_cycle();
  body["results"][0]["features"] = {{"x", std::numeric_limits<double>::quiet_NaN()}};
  expect_refusal([&] { parse_cycle_request(body); }, "results[0].features.x must be a finite number");
}

TEST(ParseCycleRequest, FeatureNamesAndCountsAreBounded) {
  auto empty_name = valid_cycle();
  empty_name["results"][0]["features"] = {{"", 1}};
  expect_refusal([&] { parse_cycle_request(empty_name); }, "results[0].features names must be 1 to 256 bytes");
  auto long_name = valid_cycle();
  long_name["results"][0]["features"] = {{std::string(257, 'f'), 1}};
  expect_refusal([&] { parse_cycle_request(long_name); }, "results[0].features names");
  auto many = valid_cycle();
  json features = json::object();
  for (int i = 0; i < 257; ++i) {
    std::string name = "f";
    name.append(std::to_string(i));
    features[name] = i;
  }
  many["results"][0]["features"] = features;
  expect_refusal([&] { parse_cycle_request(many); }, "results[0].features may hold at most 256 entries");
  features.erase("f0");
  many["results"][0]["features"] = features;
  EXPECT_EQ(parse_cycle_request(many).results[0].features.size(), 256u);
}

TEST(ParseCycleRequest, InvalidTestNamesAndCycleIdsAreRefused) {
  auto empty_test = valid_cycle();
  empty_test["results"][1]["test"] = "";
  expect_refusal([&] { parse_cycle_request(empty_test); }, "results[1].test must be 1 to 4096 bytes of valid UTF-8");
  auto long_test = valid_cycle();
  long_test["results"][0]["test"] = std::string(4097, 't');
  expect_refusal([&] { parse_cycle_request(long_test); }, "results[0].test must be 1 to 4096 bytes");
  auto empty_cycle = valid_cycle();
  empty_cycle["cycle"] = "";
  expect_refusal([&] { parse_cycle_request(empty_cycle); }, "cycle must be 1 to 256 bytes");
  auto control = valid_cycle();
  control["cycle"] = "a\nb";
  expect_refusal([&] { parse_cycle_request(control); }, "without control characters");
  auto long_cycle = valid_cycle();
  long_cycle["cycle"] = std::string(257, 'c');
  expect_refusal([&] { parse_cycle_request(long_cycle); }, "cycle must be 1 to 256 bytes");
}

// ---- content_hash ----

TEST(ContentHash, SameContentGivesTheSameHash) {
  EXPECT_EQ(parse_cycle_request(valid_cycle()).content_hash, parse_cycle_request(valid_cycle()).content_hash);
  const std::vector<tcp::TestResult> results = {result("a", Verdict::passed, 1.0), result("b", Verdict::failed, 2.0)};
  EXPECT_EQ(content_hash("c1", results), content_hash("c1", results));
}

TEST(ContentHash, IsPinnedSoStoredRetriesKeepMatchingAcrossReleases) {
  // A changed encoding would turn every retry of a cycle posted before the upgrade into a 409.
  const std::vector<tcp::TestResult> results = {result("a", Verdict::passed, 1.0), result("b", Verdict::failed, 2.0)};
  EXPECT_EQ(content_hash("c1", results), "d42a1682c7c59c460b0a3db5399ab5f3");
  EXPECT_EQ(content_hash("c1", {}), "68a857bead87b767cb1bb46cc2e8e58a");
}

TEST(ContentHash, NegativeZeroDurationEqualsPositiveZero) {
  const std::vector<tcp::TestResult> pos = {result("a", Verdict::passed, 0.0)};
  const std::vector<tcp::TestResult> neg = {result("a", Verdict::passed, -0.0)};
  EXPECT_EQ(content_hash("c1", pos), content_hash("c1", neg));
  auto pos_feature = pos;
  pos_feature[0].features.emplace_back("x", 0.0);
  auto neg_feature = pos;
  neg_feature[0].features.emplace_back("x", -0.0);
  EXPECT_EQ(content_hash("c1", pos_feature), content_hash("c1", neg_feature));
  // -0 parsed from JSON is accepted as a duration (it is >= 0) and hashes like 0.
  const auto from_json = parse_cycle_request(json::parse(R"({"cycle":"c1","results":[{"test":"a","verdict":"passed","duration":-0.0}]})"));
  EXPECT_EQ(from_json.content_hash, content_hash("c1", pos));
}

TEST(ContentHash, TheFlakyMarkChangesIt) {
  std::vector<tcp::TestResult> results = {result("a", Verdict::passed, 1.0), result("b", Verdict::passed, 1.0)};
  const std::string plain = content_hash("c1", results);
  results[0].flaky = true;
  const std::string first_flaky = content_hash("c1", results);
  EXPECT_NE(first_flaky, plain);
  results[0].flaky = false;
  results[1].flaky = true;
  EXPECT_NE(content_hash("c1", results), plain);
  EXPECT_NE(content_hash("c1", results), first_flaky);  // which result is flaky matters
}

TEST(ContentHash, EveryPartOfTheContentChangesIt) {
  const std::vector<tcp::TestResult> base = {result("a", Verdict::passed, 1.0), result("b", Verdict::failed, 2.0)};
  std::set<std::string> hashes = {content_hash("c1", base)};
  auto add = [&](const std::string& cycle, const std::vector<tcp::TestResult>& results) {
    EXPECT_TRUE(hashes.insert(content_hash(cycle, results)).second) << "collision for a variant of " << cycle;
  };
  add("c2", base);
  auto v = base;
  v[0].test = "A";
  add("c1", v);
  v = base;
  v[1].verdict = Verdict::error;
  add("c1", v);
  v = base;
  v[0].duration = 1.0000001;
  add("c1", v);
  v = base;
  std::swap(v[0], v[1]);
  add("c1", v);  // order matters
  v = base;
  v.pop_back();
  add("c1", v);
  v = base;
  v[0].features.emplace_back("loc", 1.0);
  add("c1", v);
  v[0].features[0].second = 2.0;
  add("c1", v);
  // Length prefixes: moving bytes between the id and a test name changes the hash.
  add("c1a", {result("", Verdict::passed, 1.0), result("b", Verdict::failed, 2.0)});
}

// ---- parse_prioritize_request ----

TEST(ParsePrioritizeRequest, ReadsTestsCycleAndBudgetAndDropsLaterDuplicates) {
  const auto r = parse_prioritize_request(json::parse(R"({"tests":["b","a","b","c","a"],"cycle":"c9","time_budget":12.5})"));
  EXPECT_EQ(r.tests, (std::vector<std::string>{"b", "a", "c"}));
  ASSERT_TRUE(r.cycle.has_value());
  EXPECT_EQ(*r.cycle, "c9");
  ASSERT_TRUE(r.time_budget.has_value());
  EXPECT_DOUBLE_EQ(*r.time_budget, 12.5);
}

TEST(ParsePrioritizeRequest, NullCycleAndBudgetAreAbsent) {
  const auto r = parse_prioritize_request(json::parse(R"({"tests":[],"cycle":null,"time_budget":null})"));
  EXPECT_TRUE(r.tests.empty());
  EXPECT_FALSE(r.cycle.has_value());
  EXPECT_FALSE(r.time_budget.has_value());
}

TEST(ParsePrioritizeRequest, RefusalsNameTheField) {
  expect_refusal([] { parse_prioritize_request(json::array()); }, "the request body must be a JSON object");
  expect_refusal([] { parse_prioritize_request(json::object()); }, "tests is required");
  expect_refusal([] { parse_prioritize_request(json::parse(R"({"tests":"a"})")); }, "tests must be an array of test names");
  expect_refusal([] { parse_prioritize_request(json::parse(R"({"tests":["a",2]})")); }, "tests[1] must be a string");
  expect_refusal([] { parse_prioritize_request(json::parse(R"({"tests":["a",""]})")); }, "tests[1] must be 1 to 4096 bytes");
  expect_refusal([] { parse_prioritize_request(json::parse(R"({"tests":[],"cycle":""})")); }, "cycle must be 1 to 256");
  expect_refusal([] { parse_prioritize_request(json::parse(R"({"tests":[],"cycle":7})")); }, "cycle must be a string");
  expect_refusal([] { parse_prioritize_request(json::parse(R"({"tests":[],"time_budget":-1})")); },
                 "time_budget must be finite and >= 0");
  expect_refusal([] { parse_prioritize_request(json::parse(R"({"tests":[],"time_budget":"10"})")); },
                 "time_budget must be a number of seconds");
}

// ---- parse_prioritize_query ----

TEST(ParsePrioritizeQuery, DefaultsWithNoParameters) {
  const auto q = parse_prioritize_query({});
  EXPECT_FALSE(q.cycle.has_value());
  EXPECT_FALSE(q.time_budget.has_value());
  EXPECT_FALSE(q.limit.has_value());
  EXPECT_EQ(q.format, PrioritizeResponseFormat::json);
}

TEST(ParsePrioritizeQuery, ReadsEveryParameter) {
  const httplib::Params params = {{"cycle", "refs/main 1"}, {"time_budget", "90.5"}, {"limit", "20"}, {"format", "text"}};
  const auto q = parse_prioritize_query(params);
  EXPECT_EQ(q.cycle, "refs/main 1");
  EXPECT_DOUBLE_EQ(*q.time_budget, 90.5);
  EXPECT_EQ(q.limit, 20u);
  EXPECT_EQ(q.format, PrioritizeResponseFormat::text);
  EXPECT_EQ(parse_prioritize_query({{"format", "json"}}).format, PrioritizeResponseFormat::json);
  EXPECT_DOUBLE_EQ(*parse_prioritize_query({{"time_budget", "0"}}).time_budget, 0.0);
  EXPECT_EQ(parse_prioritize_query({{"limit", "1"}}).limit, 1u);
  EXPECT_EQ(parse_prioritize_query({{"limit", "1000000"}}).limit, kMaxPrioritizeTests);
}

TEST(ParsePrioritizeQuery, BadTimeBudgetIsRefusedNamingTheValue) {
  for (const char* bad : {"", "abc", "-1", "1s", "1 ", " 1", "0x10", "inf", "nan", "1e999", "2e13"}) {
    SCOPED_TRACE(bad);
    expect_refusal([&] { parse_prioritize_query({{"time_budget", bad}}); },
                   std::string("time_budget must be a finite number of seconds in 0..1e+13, got '") + bad + "'");
  }
  EXPECT_DOUBLE_EQ(*parse_prioritize_query({{"time_budget", "1e13"}}).time_budget, 1e13);
}

TEST(ParseCycleRequest, AHugeFiniteDurationIsRefusedNamingTheBound) {
  // 1e308 is a finite double, but two of them overflow a cycle's time sum to infinity.
  expect_refusal([] {
    parse_cycle_request(json::parse(
        R"({"cycle":"1","results":[{"test":"a","verdict":"failed","duration":1e308},{"test":"b","verdict":"passed","duration":1e308}]})"));
  }, "results[0].duration must be at most 1e+07 seconds");
  const auto r = parse_cycle_request(json::parse(R"({"cycle":"1","results":[{"test":"a","verdict":"failed","duration":1e7}]})"));
  EXPECT_DOUBLE_EQ(r.results[0].duration, 1e7);
}

TEST(ParsePrioritizeRequest, ATimeBudgetAboveAnyCycleIsRefused) {
  expect_refusal([] { parse_prioritize_request(json::parse(R"({"tests":[],"time_budget":1e300})")); },
                 "time_budget must be at most 1e+13 seconds");
}

TEST(ParsePrioritizeQuery, BadLimitIsRefusedNamingTheRange) {
  for (const char* bad : {"", "0", "-1", "+1", "1.5", "12x", "1000001", "99999999999999999999999"}) {
    SCOPED_TRACE(bad);
    expect_refusal([&] { parse_prioritize_query({{"limit", bad}}); },
                   std::string("limit must be an integer in 1..1000000, got '") + bad + "'");
  }
}

TEST(ParsePrioritizeQuery, BadFormatAndCycleAreRefused) {
  expect_refusal([] { parse_prioritize_query({{"format", "xml"}}); }, "format must be json or text, got 'xml'");
  expect_refusal([] { parse_prioritize_query({{"format", "TEXT"}}); }, "format must be json or text");
  expect_refusal([] { parse_prioritize_query({{"cycle", ""}}); }, "cycle must be 1 to 256");
  expect_refusal([] { parse_prioritize_query({{"cycle", "a\tb"}}); }, "without control characters");
}

TEST(ParsePrioritizeQuery, ARepeatedParameterIsRefused) {
  expect_refusal([] { parse_prioritize_query({{"limit", "1"}, {"limit", "2"}}); }, "limit may be given only once");
  expect_refusal([] { parse_prioritize_query({{"cycle", "a"}, {"cycle", "a"}}); }, "cycle may be given only once");
}

TEST(ParsePrioritizeQuery, UnknownParametersAreIgnored) {
  EXPECT_NO_THROW(parse_prioritize_query({{"verbose", "1"}}));
}

// ---- parse_evaluation_limit ----

TEST(ParseEvaluationLimit, DefaultsTo100AndAcceptsTheRange) {
  EXPECT_EQ(parse_evaluation_limit({}), kDefaultEvaluationLimit);
  EXPECT_EQ(parse_evaluation_limit({}), 100u);
  EXPECT_EQ(parse_evaluation_limit({{"limit", "1"}}), 1u);
  EXPECT_EQ(parse_evaluation_limit({{"limit", "10000"}}), kMaxEvaluationLimit);
}

TEST(ParseEvaluationLimit, OutOfRangeIsRefused) {
  for (const char* bad : {"0", "10001", "-5", "x", ""}) {
    SCOPED_TRACE(bad);
    expect_refusal([&] { parse_evaluation_limit({{"limit", bad}}); },
                   std::string("limit must be an integer in 1..10000, got '") + bad + "'");
  }
  expect_refusal([] { parse_evaluation_limit({{"limit", "1"}, {"limit", "1"}}); }, "limit may be given only once");
}

}  // namespace
}  // namespace qprio::server
