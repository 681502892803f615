// A cycle's executed order in-process: read from the body, refused with the entry named, hashed only
// when given; scored by evaluate_cycle (executed, then served, then
// the model's order; skipped tests neither ranked nor scored) with the detection points of that order;
// and the core rules beside it: skipped-only tests and absent collection errors rank last, a collection
// error's known tests take over its failure.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "core/tcp/collection_errors.h"
#include "core/tcp/change_set.h"
#include "core/tcp/prioritizer.h"
#include "server/http/api_error.h"
#include "server/http/api_requests.h"
#include "server/service/cycle_evaluation.h"
#include "server/service/cycle_identity.h"
#include "tests/support/server_fixture.h"

namespace qprio::server {
namespace {

using nlohmann::json;
using qprio::testing::api_error_of;

json body_with(const json& executed) {
  json results = json::array();
  for (const char* t : {"a", "b", "c", "d"}) results.push_back({{"test", t}, {"verdict", "passed"}, {"duration", 1.0}});
  json body = {{"cycle", "c1"}, {"results", results}};
  if (!executed.is_null()) body["executed_order"] = executed;
  return body;
}

CycleRequest cycle_from(const json& body) { return parse_cycle_body(body.dump()); }

TEST(ExecutedOrderRequest, TheOrderIsReadAndHashed) {
  const CycleRequest given = cycle_from(body_with(json::array({"c", "a"})));
  EXPECT_EQ(given.executed_order, (std::vector<std::string>{"c", "a"}));
  // Part of the content: another order, or none, is another hash; none hashes as before the field.
  EXPECT_NE(cycle_content_hash(cycle_from(body_with(json::array({"a", "c"})))), cycle_content_hash(given));
  const CycleRequest plain = cycle_from(body_with(nullptr));
  EXPECT_NE(cycle_content_hash(plain), cycle_content_hash(given));
  EXPECT_EQ(cycle_content_hash(plain), content_hash(plain.cycle, plain.results, plain.revision, plain.changed_files));
  EXPECT_EQ(cycle_content_hash(cycle_from(body_with(json::array()))), cycle_content_hash(plain));
  // The member may come before the results it is checked against.
  const CycleRequest first = parse_cycle_body(
      R"({"executed_order":["b"],"cycle":"c1","results":[{"test":"a","verdict":"passed","duration":1},)"
      R"({"test":"b","verdict":"passed","duration":1}]})");
  EXPECT_EQ(first.executed_order, (std::vector<std::string>{"b"}));
}

TEST(ExecutedOrderRequest, ADuplicateAnUnknownIdOrANonStringIsRefusedNamingTheEntry) {
  const auto message = [](const json& executed) {
    return std::string(api_error_of([&] { parse_cycle_body(body_with(executed).dump()); }).what());
  };
  EXPECT_NE(message(json::array({"a", "b", "c", "a"})).find("executed_order[3] repeats"), std::string::npos);
  EXPECT_NE(message(json::array({"a", "b", "c", "zz"})).find("executed_order[3] is not the test"), std::string::npos);
  EXPECT_NE(message(json::array({"a", "b", "c", true})).find("executed_order[3] must be a string"), std::string::npos);
  EXPECT_NE(message(json::object()).find("executed_order must be an array"), std::string::npos);
  EXPECT_NE(message(json::array({"a", "b", "c", "d", "a", "b"})).find("executed_order[4] repeats"), std::string::npos);
  // An entry is looked at in order: the first wrong one is named, a non-string after the results' count is
  // past a repeated or unknown one.
  EXPECT_NE(message(json::array({"zz", 1})).find("executed_order[1] must be a string"), std::string::npos);
  EXPECT_NE(message(json::array({"a", "b", "c", "d", "a", 7})).find("executed_order[4] repeats"), std::string::npos);
}

tcp::MergedResult merged(const std::string& test, tcp::Verdict verdict, double duration = 1.0) {
  tcp::MergedResult r;
  r.test = test;
  r.verdict = verdict;
  r.attempts = 1;
  r.duration = duration;
  return r;
}

TEST(ExecutedOrderEvaluation, ScoresTheExecutedOrderThenTheServedOneSkippingSkippedTests) {
  const tcp::Prioritizer model;
  std::vector<tcp::MergedResult> cycle;
  for (const char* t : {"t0", "t1", "t2", "t3", "t4", "t5", "t6", "t7", "t8", "t9"})
    cycle.push_back(merged(t, tcp::Verdict::passed));
  cycle[6].verdict = tcp::Verdict::failed;
  cycle.push_back(merged("skipped", tcp::Verdict::skipped));
  store::ServedOrder served;
  served.order = {"t0", "t1", "t2", "t3", "t4", "t5", "t6", "t7", "t8", "t9", "skipped"};
  std::vector<tcp::Prioritizer::TestId> looked_up;
  for (const auto& m : cycle) looked_up.push_back(model.id_of(m.test));
  const auto plain = evaluate_cycle(cycle, looked_up, served, model, tcp::ChangeSet{});
  EXPECT_EQ(plain.source, store::EvaluationSource::served);
  EXPECT_NEAR(*plain.apfd, 1.0 - 7.0 / 10 + 1.0 / 20, 1e-12);

  std::vector<tcp::Prioritizer::TestId> ids(cycle.size(), tcp::Prioritizer::kUnknownTest);
  const std::vector<std::string> executed = {"skipped", "t0", "t1", "t2", "t6"};
  const auto e = evaluate_cycle(cycle, ids, served, model, {}, executed);
  EXPECT_EQ(e.source, store::EvaluationSource::executed);
  EXPECT_NEAR(*e.apfd, 1.0 - 4.0 / 10 + 1.0 / 20, 1e-12);
  EXPECT_NEAR(*e.first_failure_seconds, 4.0, 1e-12);
  ASSERT_TRUE(e.detection.has_value());
  ASSERT_EQ(e.detection->qprio.size(), 1u);
  EXPECT_NEAR(e.detection->qprio[0], 0.4, 1e-12);
  // Without a served order the rest follows in the model's order; still "executed".
  const auto alone = evaluate_cycle(cycle, ids, std::nullopt, model, {}, executed);
  EXPECT_EQ(alone.source, store::EvaluationSource::executed);
  EXPECT_NEAR(*alone.apfd, *e.apfd, 1e-12);
}

// Learns `cycles` cycles of `results` on one prioritizer.
tcp::Prioritizer learned(const std::vector<std::vector<tcp::MergedResult>>& cycles) {
  tcp::Prioritizer p;
  for (const auto& c : cycles) p.learn(c);
  return p;
}

TEST(TrailingTests, ASkippedOnlyTestRanksAfterEveryTestThatRunsAndOrdersOfRunTestsAreUntouched) {
  std::vector<tcp::MergedResult> c0 = {merged("a", tcp::Verdict::passed), merged("b", tcp::Verdict::failed),
                                       merged("s", tcp::Verdict::skipped)};
  const tcp::Prioritizer p = learned({c0, c0, c0});
  const std::vector<std::string> with_skipped = {"s", "a", "new", "b"};
  const auto order = p.rank(with_skipped);
  EXPECT_EQ(order.back(), 0u);
  // The same tests without it: the same relative order.
  const std::vector<std::string> without = {"a", "new", "b"};
  const auto plain = p.rank(without);
  std::vector<std::string> a, b;
  for (std::size_t k : order)
    if (with_skipped[k] != "s") a.push_back(with_skipped[k]);
  for (std::size_t k : plain) b.push_back(without[k]);
  EXPECT_EQ(a, b);
}

TEST(TrailingTests, AnIdThatOnlyErroredLeadsWhilePresentAndTrailsOnceAbsent) {
  std::vector<tcp::MergedResult> broken = {merged("a", tcp::Verdict::passed), merged("f.py", tcp::Verdict::error)};
  std::vector<tcp::MergedResult> fixed = {merged("a", tcp::Verdict::passed)};
  const std::vector<std::string> tests = {"a", "f.py"};
  EXPECT_EQ(learned({fixed, broken}).rank(tests).front(), 1u);  // still erroring: it leads
  EXPECT_EQ(learned({fixed, broken, fixed}).rank(tests).back(), 1u);
  // A test that errored once but also ran for real is a test: it keeps its place by its failures.
  std::vector<tcp::MergedResult> failing = {merged("a", tcp::Verdict::passed), merged("f.py", tcp::Verdict::failed)};
  EXPECT_EQ(learned({failing, broken, fixed}).rank(tests).front(), 1u);
}

TEST(CollectionErrors, TheFilesKnownTestsAbsentFromTheCycleTakeOverItsFailure) {
  auto with_file = [](const std::string& test, tcp::Verdict v, const std::string& file) {
    auto r = merged(test, v, 2.0);
    r.file = file;
    return r;
  };
  const std::vector<tcp::MergedResult> before = {
      with_file("tests/b.py::test_x", tcp::Verdict::passed, "tests/b.py"),
      with_file("tests/b.py::TestK::test_y", tcp::Verdict::passed, "tests/b.py"),
      with_file("test y of b", tcp::Verdict::passed, "tests/b.py"),  // its file says it, not its id
      with_file("tests/bb.py::test_z", tcp::Verdict::passed, "tests/bb.py"),
      with_file("tests/ok.py::test_o", tcp::Verdict::passed, "tests/ok.py"),
      merged("tests/b.py::never_ran", tcp::Verdict::skipped)};
  const tcp::Prioritizer p = learned({before});
  const std::vector<tcp::MergedResult> cycle = {with_file("tests/b.py", tcp::Verdict::error, "tests/b.py"),
                                                with_file("tests/ok.py::test_o", tcp::Verdict::passed, "tests/ok.py")};
  const auto taken = tcp::collection_error_results(cycle, p);
  std::vector<std::string> names;
  for (const auto& r : taken) {
    names.push_back(r.test);
    EXPECT_EQ(r.verdict, tcp::Verdict::error);
    EXPECT_DOUBLE_EQ(r.duration, 2.0);  // its expected duration: its history's durations stay honest
  }
  EXPECT_EQ(names, (std::vector<std::string>{"tests/b.py::test_x", "tests/b.py::TestK::test_y", "test y of b"}));
  // Without an error there is nothing to take over.
  EXPECT_TRUE(tcp::collection_error_results(before, p).empty());
  EXPECT_TRUE(tcp::belongs_to("tests/b.py", "tests/b.py::t", ""));
  EXPECT_FALSE(tcp::belongs_to("tests/b.py", "tests/b.pyx::t", ""));
  EXPECT_FALSE(tcp::belongs_to("tests/b.py", "tests/b.py", ""));
}

}  // namespace
}  // namespace qprio::server
