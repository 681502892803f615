// Typed requests from HTTP: parse_cycle_body, parse_prioritize_body, parse_prioritize_query,
// parse_evaluation_limit; the content hash the service gives a cycle, pinned.
#include <gtest/gtest.h>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <limits>
#include <set>
#include <string>

#include "server/http/api_error.h"
#include "server/http/api_requests.h"
#include "server/service/cycle_identity.h"
#include "server/service/validation.h"
#include "tests/support/server_fixture.h"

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

// The bodies are built as json trees and posted as their text.
CycleRequest cycle_from(const json& body) { return parse_cycle_body(body.dump()); }
PrioritizeRequest prioritize_from(const json& body) { return parse_prioritize_body(body.dump()); }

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

TEST(ParseCycleBody, ReadsEveryField) {
  const CycleRequest r = cycle_from(valid_cycle());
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
  EXPECT_EQ(cycle_content_hash(r), content_hash(r.cycle, r.results));
  EXPECT_EQ(cycle_content_hash(r).size(), 32u);
}

TEST(ParseCycleBody, AnEmptyResultListIsAccepted) {
  EXPECT_TRUE(cycle_from(json::parse(R"({"cycle":"c","results":[]})")).results.empty());
}

TEST(ParseCycleBody, ExtraFieldsAreIgnored) {
  auto body = valid_cycle();
  body["commit"] = "abc";
  body["results"][0]["classname"] = "x";
  EXPECT_EQ(cycle_from(body).results.size(), 4u);
}

TEST(ParseCycleBody, ANonObjectBodyIsRefused) {
  expect_refusal([] { cycle_from(json::array()); }, "the request body must be a JSON object");
  expect_refusal([] { cycle_from(json("x")); }, "must be a JSON object");
}

TEST(ParseCycleBody, MissingFieldsAreNamed) {
  expect_refusal([] { cycle_from(json::parse(R"({"results":[]})")); }, "cycle is required");
  expect_refusal([] { cycle_from(json::parse(R"({"cycle":"c"})")); }, "results is required");
  expect_refusal([] { cycle_from(json::parse(R"({"cycle":"c","results":[{"verdict":"passed","duration":1}]})")); },
                 "results[0].test is required");
  expect_refusal(
      [] { cycle_from(json::parse(R"({"cycle":"c","results":[{"test":"a","verdict":"passed","duration":1},{"test":"b","duration":1}]})")); },
      "results[1].verdict is required");
  expect_refusal([] { cycle_from(json::parse(R"({"cycle":"c","results":[{"test":"a","verdict":"passed"}]})")); },
                 "results[0].duration is required");
}

TEST(ParseCycleBody, WrongTypesAreNamed) {
  expect_refusal([] { cycle_from(json::parse(R"({"cycle":1,"results":[]})")); }, "cycle must be a string");
  expect_refusal([] { cycle_from(json::parse(R"({"cycle":"c","results":{}})")); }, "results must be an array");
  expect_refusal([] { cycle_from(json::parse(R"({"cycle":"c","results":[1]})")); }, "results[0] must be an object");
  expect_refusal([] { cycle_from(json::parse(R"({"cycle":"c","results":[{"test":5,"verdict":"passed","duration":1}]})")); },
                 "results[0].test must be a string");
  expect_refusal(
      [] { cycle_from(json::parse(R"({"cycle":"c","results":[{"test":"a","verdict":"passed","duration":"1"}]})")); },
      "results[0].duration must be a number of seconds");
  expect_refusal(
      [] { cycle_from(json::parse(R"({"cycle":"c","results":[{"test":"a","verdict":"passed","duration":1,"flaky":"yes"}]})")); },
      "results[0].flaky must be a boolean");
  expect_refusal(
      [] { cycle_from(json::parse(R"({"cycle":"c","results":[{"test":"a","verdict":"passed","duration":1,"features":[1]}]})")); },
      "results[0].features must be an object of numbers");
  expect_refusal(
      [] { cycle_from(json::parse(R"({"cycle":"c","results":[{"test":"a","verdict":"passed","duration":1,"features":{"loc":"x"}}]})")); },
      "results[0].features.loc must be a finite number");
}

TEST(ParseCycleBody, BadVerdictIsRefused) {
  for (const char* verdict : {R"("PASSED")", R"("pass")", R"("")", "1", "null", "true"}) {
    SCOPED_TRACE(verdict);
    const json body = json::parse(std::string(R"({"cycle":"c","results":[{"test":"a","duration":1,"verdict":)") + verdict + "}]}");
    expect_refusal([&] { cycle_from(body); }, "results[0].verdict must be one of passed, failed, error, skipped");
  }
}

TEST(ParseCycleBody, NegativeDurationsAreRefused) {
  for (const double bad : {-1.0, -1e-9}) {
    SCOPED_TRACE(bad);
    auto body = valid_cycle();
    body["results"][2]["duration"] = bad;
    expect_refusal([&] { cycle_from(body); }, "results[2].duration must be finite and >= 0");
  }
  // NaN and infinity have no JSON spelling: a tree holding one is written as null.
  auto body = valid_cycle();
  body["results"][2]["duration"] = std::numeric_limits<double>::quiet_NaN();
  expect_refusal([&] { cycle_from(body); }, "results[2].duration must be a number of seconds");
}

TEST(ParseCycleBody, NonFiniteFeatureValuesAreRefused) {
  auto body = valid_cycle();
  body["results"][0]["features"] = {{"x", std::numeric_limits<double>::quiet_NaN()}};
  expect_refusal([&] { cycle_from(body); }, "results[0].features.x must be a finite number");
}

TEST(ParseCycleBody, FeatureNamesAndCountsAreBounded) {
  auto empty_name = valid_cycle();
  empty_name["results"][0]["features"] = {{"", 1}};
  expect_refusal([&] { cycle_from(empty_name); }, "results[0].features names must be 1 to 256 bytes");
  auto long_name = valid_cycle();
  long_name["results"][0]["features"] = {{std::string(257, 'f'), 1}};
  expect_refusal([&] { cycle_from(long_name); }, "results[0].features names");
  auto many = valid_cycle();
  json features = json::object();
  for (int i = 0; i < 257; ++i) {
    std::string name = "f";
    name.append(std::to_string(i));
    features[name] = i;
  }
  many["results"][0]["features"] = features;
  expect_refusal([&] { cycle_from(many); }, "results[0].features may hold at most 256 entries");
  features.erase("f0");
  many["results"][0]["features"] = features;
  EXPECT_EQ(cycle_from(many).results[0].features.size(), 256u);
}

TEST(ParseCycleBody, InvalidTestNamesAndCycleIdsAreRefused) {
  auto empty_test = valid_cycle();
  empty_test["results"][1]["test"] = "";
  expect_refusal([&] { cycle_from(empty_test); }, "results[1].test must be 1 to 4096 bytes of valid UTF-8");
  auto long_test = valid_cycle();
  long_test["results"][0]["test"] = std::string(4097, 't');
  expect_refusal([&] { cycle_from(long_test); }, "results[0].test must be 1 to 4096 bytes");
  auto empty_cycle = valid_cycle();
  empty_cycle["cycle"] = "";
  expect_refusal([&] { cycle_from(empty_cycle); }, "cycle must be 1 to 256 bytes");
  auto control = valid_cycle();
  control["cycle"] = "a\nb";
  expect_refusal([&] { cycle_from(control); }, "without control characters");
  auto long_cycle = valid_cycle();
  long_cycle["cycle"] = std::string(257, 'c');
  expect_refusal([&] { cycle_from(long_cycle); }, "cycle must be 1 to 256 bytes");
}

// ---- a JSON object's rules: repeated members, member order, the whole body is JSON ----

TEST(ParseCycleBody, ARepeatedMemberTakesItsLastValueAsAJsonObjectDoes) {
  const CycleRequest r = parse_cycle_body(
      R"({"cycle":7,"cycle":"c2","results":[{"test":"a","verdict":"x","verdict":"failed","duration":1,"duration":2}],)"
      R"("revision":"r1","revision":null})");
  EXPECT_EQ(r.cycle, "c2");  // the refused first value does not count
  ASSERT_EQ(r.results.size(), 1u);
  EXPECT_EQ(r.results[0].verdict, Verdict::failed);
  EXPECT_EQ(r.results[0].duration, 2.0);
  EXPECT_FALSE(r.revision.has_value());
  expect_refusal([] { parse_cycle_body(R"({"cycle":"c","cycle":7,"results":[]})"); }, "cycle must be a string");
  const CycleRequest twice = parse_cycle_body(
      R"({"cycle":"c","results":[{"test":"a","verdict":"passed","duration":1}],"results":[]})");
  EXPECT_TRUE(twice.results.empty());
}

TEST(ParseCycleBody, FeaturesAreReadByNameWithARepeatedNamesLastValue) {
  const CycleRequest r = parse_cycle_body(
      R"({"cycle":"c","results":[{"test":"a","verdict":"passed","duration":1,"features":{"b":1,"a":2,"b":3}}]})");
  EXPECT_EQ(r.results[0].features, (tcp::FeatureList{{"a", 2.0}, {"b", 3.0}}));
  // The bound counts distinct names.
  std::string features = R"({"f0":0)";
  for (int i = 0; i < 300; ++i) features.append(",\"f").append(std::to_string(i % 256)).append("\":1");
  const CycleRequest many = parse_cycle_body(R"({"cycle":"c","results":[{"test":"a","verdict":"passed","duration":1,"features":)" +
                                             features + "}}]}");
  EXPECT_EQ(many.results[0].features.size(), 256u);
}

TEST(ParseCycleBody, RefusalsAreAnsweredInTheMembersOrderNotTheBodys) {
  expect_refusal([] { parse_cycle_body(R"({"results":[1],"cycle":7})"); }, "cycle must be a string");
  expect_refusal([] { parse_cycle_body(R"({"results":[1]})"); }, "cycle is required");
  expect_refusal([] { parse_cycle_body(R"({"revision":5,"results":[1],"cycle":"c"})"); }, "results[0] must be an object");
  expect_refusal([] { parse_cycle_body(R"({"cycle":"c","results":[{"file":1,"duration":"x","verdict":"passed"}]})"); },
                 "results[0].test is required");
  expect_refusal([] { parse_cycle_body(R"({"cycle":"c","results":[{"file":1,"duration":"x","test":"a","verdict":"passed"}]})"); },
                 "results[0].duration must be a number of seconds");
  // The first bad result is the one named.
  expect_refusal([] { parse_cycle_body(R"({"cycle":"c","results":[{"test":"a","verdict":"passed","duration":1},7,{}]})"); },
                 "results[1] must be an object");
}

TEST(ParseCycleBody, ASyntaxErrorAnywhereComesBeforeAnyRefusal) {
  for (const char* body : {R"({"cycle":7,"results":[],"extra":tru})", R"({"cycle":7,"results":[],"extra":[1,{"k":01}]})",
                           R"({"cycle":"c","results":[{"test":5,"verdict":"passed","duration":1,"x":"\q"}]})",
                           R"({"cycle":"c","results":[{"test":"a","verdict":"passed","duration":1,"flaky":[nul]}]})",
                           R"({"cycle":[1,2,],"results":[]})"}) {
    SCOPED_TRACE(body);
    const ApiError e = api_error_of([&] { parse_cycle_body(body); });
    EXPECT_EQ(e.status(), 400);
    EXPECT_EQ(e.code(), "invalid_json") << e.what();
  }
}

TEST(ParseCycleBody, TooManyResultsIsRefusedBeforeTheFirstBadOne) {
  std::string body = R"({"cycle":"x","results":[0)";
  for (std::size_t i = 0; i < kMaxResultsPerCycle; ++i) body += ",0";
  body += "]}";
  expect_refusal([&] { parse_cycle_body(body); }, "results may hold at most 1000000 entries, got 1000001");
}

// ---- content_hash ----

TEST(ContentHash, SameContentGivesTheSameHash) {
  EXPECT_EQ(cycle_content_hash(cycle_from(valid_cycle())), cycle_content_hash(cycle_from(valid_cycle())));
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
  const auto from_json = cycle_from(json::parse(R"({"cycle":"c1","results":[{"test":"a","verdict":"passed","duration":-0.0}]})"));
  EXPECT_EQ(cycle_content_hash(from_json), content_hash("c1", pos));
  EXPECT_EQ(from_json.results[0].duration, 0.0);
  EXPECT_FALSE(std::signbit(from_json.results[0].duration));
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
  v[0].test.assign(1, 'A');  // (GCC 12's -Wrestrict misfires on assigning the literal here)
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

TEST(ParsePrioritizeBody, ReadsTestsCycleAndBudgetAndDropsLaterDuplicates) {
  const auto r = prioritize_from(json::parse(R"({"tests":["b","a","b","c","a"],"cycle":"c9","time_budget":12.5})"));
  EXPECT_EQ(r.tests, (std::vector<std::string>{"b", "a", "c"}));
  ASSERT_TRUE(r.cycle.has_value());
  EXPECT_EQ(*r.cycle, "c9");
  ASSERT_TRUE(r.time_budget.has_value());
  EXPECT_DOUBLE_EQ(*r.time_budget, 12.5);
}

TEST(ParsePrioritizeBody, NullCycleAndBudgetAreAbsent) {
  const auto r = prioritize_from(json::parse(R"({"tests":[],"cycle":null,"time_budget":null})"));
  EXPECT_TRUE(r.tests.empty());
  EXPECT_FALSE(r.cycle.has_value());
  EXPECT_FALSE(r.time_budget.has_value());
}

TEST(ParsePrioritizeBody, RefusalsNameTheField) {
  expect_refusal([] { prioritize_from(json::array()); }, "the request body must be a JSON object");
  expect_refusal([] { prioritize_from(json::object()); }, "tests is required");
  expect_refusal([] { prioritize_from(json::parse(R"({"tests":"a"})")); }, "tests must be an array of test names");
  expect_refusal([] { prioritize_from(json::parse(R"({"tests":["a",2]})")); }, "tests[1] must be a string");
  expect_refusal([] { prioritize_from(json::parse(R"({"tests":["a",""]})")); }, "tests[1] must be 1 to 4096 bytes");
  expect_refusal([] { prioritize_from(json::parse(R"({"tests":[],"cycle":""})")); }, "cycle must be 1 to 256");
  expect_refusal([] { prioritize_from(json::parse(R"({"tests":[],"cycle":7})")); }, "cycle must be a string");
  expect_refusal([] { prioritize_from(json::parse(R"({"tests":[],"time_budget":-1})")); },
                 "time_budget must be finite and >= 0");
  expect_refusal([] { prioritize_from(json::parse(R"({"tests":[],"time_budget":"10"})")); },
                 "time_budget must be a number of seconds");
}

// ---- parse_prioritize_query ----

TEST(ParsePrioritizeQuery, DefaultsWithNoParameters) {
  const auto q = parse_prioritize_query({});
  EXPECT_FALSE(q.query.cycle.has_value());
  EXPECT_FALSE(q.query.time_budget.has_value());
  EXPECT_FALSE(q.query.limit.has_value());
  EXPECT_EQ(q.format, PrioritizeResponseFormat::json);
}

TEST(ParsePrioritizeQuery, ReadsEveryParameter) {
  const httplib::Params params = {{"cycle", "refs/main 1"}, {"time_budget", "90.5"}, {"limit", "20"}, {"format", "text"}};
  const auto q = parse_prioritize_query(params);
  EXPECT_EQ(q.query.cycle, "refs/main 1");
  EXPECT_DOUBLE_EQ(*q.query.time_budget, 90.5);
  EXPECT_EQ(q.query.limit, 20u);
  EXPECT_EQ(q.format, PrioritizeResponseFormat::text);
  EXPECT_EQ(parse_prioritize_query({{"format", "json"}}).format, PrioritizeResponseFormat::json);
  EXPECT_DOUBLE_EQ(*parse_prioritize_query({{"time_budget", "0"}}).query.time_budget, 0.0);
  EXPECT_EQ(parse_prioritize_query({{"limit", "1"}}).query.limit, 1u);
  EXPECT_EQ(parse_prioritize_query({{"limit", "1000000"}}).query.limit, kMaxPrioritizeTests);
}

TEST(ParsePrioritizeQuery, BadTimeBudgetIsRefusedNamingTheValue) {
  for (const char* bad : {"", "abc", "-1", "1s", "1 ", " 1", "0x10", "inf", "nan", "1e999", "2e13"}) {
    SCOPED_TRACE(bad);
    expect_refusal([&] { parse_prioritize_query({{"time_budget", bad}}); },
                   std::string("time_budget must be a finite number of seconds in 0..1e+13, got '") + bad + "'");
  }
  EXPECT_DOUBLE_EQ(*parse_prioritize_query({{"time_budget", "1e13"}}).query.time_budget, 1e13);
}

TEST(ParseCycleBody, AHugeFiniteDurationIsRefusedNamingTheBound) {
  // 1e308 is a finite double, but two of them overflow a cycle's time sum to infinity.
  expect_refusal([] {
    cycle_from(json::parse(
        R"({"cycle":"1","results":[{"test":"a","verdict":"failed","duration":1e308},{"test":"b","verdict":"passed","duration":1e308}]})"));
  }, "results[0].duration must be at most 1e+07 seconds");
  const auto r = cycle_from(json::parse(R"({"cycle":"1","results":[{"test":"a","verdict":"failed","duration":1e7}]})"));
  EXPECT_DOUBLE_EQ(r.results[0].duration, 1e7);
}

TEST(ParsePrioritizeBody, ATimeBudgetAboveAnyCycleIsRefused) {
  expect_refusal([] { prioritize_from(json::parse(R"({"tests":[],"time_budget":1e300})")); },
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
