// The subset members of prioritize (time_share, confidence, confidence_cycles, full_every, full,
// full_reason) in POST bodies (refusals naming the field), in GET queries; PUT settings bodies; GET subsets queries; and the
// subsets report's arithmetic against figures computed by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "server/http/api_error.h"
#include "server/http/api_requests.h"
#include "server/http/subset_request.h"
#include "server/service/subset_report.h"

namespace qprio::server {
namespace {

std::string refusal_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 400);
    return e.what();
  }
  ADD_FAILURE() << "no refusal";
  return {};
}

std::string body_refusal(const std::string& body) {
  return refusal_of([&] { parse_prioritize_body(body); });
}

PrioritizeRequest accepted(const std::string& body) { return parse_prioritize_body(body); }

httplib::Params params(std::vector<std::pair<std::string, std::string>> pairs) {
  httplib::Params out;
  for (auto& [k, v] : pairs) out.emplace(k, v);
  return out;
}

TEST(SubsetRequest, EveryMemberIsRead) {
  const auto r = accepted(
      R"({"tests":["a","b"],"confidence":0.9,"confidence_cycles":20,"full_every":5,"full":true,"full_reason":"QPRIO_FULL=1"})");
  EXPECT_EQ(r.subset.confidence, 0.9);
  EXPECT_EQ(r.subset.confidence_cycles, 20u);
  EXPECT_EQ(r.subset.full_every, 5u);
  EXPECT_TRUE(r.subset.full);
  EXPECT_EQ(r.subset.full_reason, "QPRIO_FULL=1");
  EXPECT_EQ(accepted(R"({"tests":["a"],"time_share":1})").subset.time_share, 1.0);
  EXPECT_EQ(accepted(R"({"tests":["a"],"time_share":0.2,"full_every":0,"confidence_cycles":10.0})").subset.full_every, 0u);
  // null is absent, as for the other members.
  const auto nulls = accepted(R"({"tests":["a"],"time_share":null,"confidence":null,"full":null,"full_reason":null})");
  EXPECT_EQ(nulls.subset, SubsetFields{});
}

TEST(SubsetRequest, BothFieldsGivenIsRefusedNamingTheSecond) {
  EXPECT_EQ(body_refusal(R"({"tests":["a"],"time_budget":60,"time_share":0.2})"),
            "time_share cannot be combined with time_budget: give at most one of time_budget, time_share, confidence");
  EXPECT_EQ(body_refusal(R"({"confidence":0.9,"tests":["a"],"time_budget":60})"),
            "confidence cannot be combined with time_budget: give at most one of time_budget, time_share, confidence");
  EXPECT_EQ(body_refusal(R"({"tests":["a"],"confidence":0.9,"time_share":0.2})"),
            "confidence cannot be combined with time_share: give at most one of time_budget, time_share, confidence");
  // A null member is not given.
  accepted(R"({"tests":["a"],"time_budget":null,"time_share":0.2})");
}

TEST(SubsetRequest, OutOfRangeSharesAreRefusedNamingTheField) {
  EXPECT_EQ(body_refusal(R"({"tests":["a"],"time_share":0})"), "time_share must be a number in (0, 1], got 0");
  EXPECT_EQ(body_refusal(R"({"tests":["a"],"time_share":1.5})"), "time_share must be a number in (0, 1], got 1.5");
  EXPECT_EQ(body_refusal(R"({"tests":["a"],"confidence":-0.5})"), "confidence must be a number in (0, 1], got -0.5");
}

TEST(SubsetRequest, WrongTypesAreRefusedNamingTheField) {
  EXPECT_EQ(body_refusal(R"({"tests":["a"],"time_share":"0.2"})"), "time_share must be a number in (0, 1], got \"0.2\"");
  EXPECT_EQ(body_refusal(R"({"tests":["a"],"confidence":true})"), "confidence must be a number in (0, 1], got true");
  EXPECT_EQ(body_refusal(R"({"tests":["a"],"full":1})"), "full must be a boolean, got 1");
  EXPECT_EQ(body_refusal(R"({"tests":["a"],"full_reason":5})"), "full_reason must be a string");
  EXPECT_EQ(body_refusal(R"({"tests":["a"],"full_every":"5"})"), "full_every must be an integer in 0..100000, got \"5\"");
}

TEST(SubsetRequest, OutOfRangeCountsAndReasonsAreRefusedNamingTheField) {
  EXPECT_EQ(body_refusal(R"({"tests":["a"],"confidence_cycles":9})"), "confidence_cycles must be an integer in 10..1000, got 9");
  EXPECT_EQ(body_refusal(R"({"tests":["a"],"confidence_cycles":1001})"),
            "confidence_cycles must be an integer in 10..1000, got 1001");
  EXPECT_EQ(body_refusal(R"({"tests":["a"],"confidence_cycles":20.5})"),
            "confidence_cycles must be an integer in 10..1000, got 20.5");
  EXPECT_EQ(body_refusal(R"({"tests":["a"],"full_every":-1})"), "full_every must be an integer in 0..100000, got -1");
  EXPECT_EQ(body_refusal(R"({"tests":["a"],"full_every":100001})"), "full_every must be an integer in 0..100000, got 100001");
  EXPECT_EQ(body_refusal(R"({"tests":["a"],"full_reason":""})"), "full_reason must be 1 to 200 bytes of valid UTF-8");
  const std::string long_reason = std::string(R"({"tests":["a"],"full_reason":")") + std::string(201, 'x') + "\"}";
  EXPECT_EQ(body_refusal(long_reason), "full_reason must be 1 to 200 bytes of valid UTF-8");
  accepted(std::string(R"({"tests":["a"],"full_reason":")") + std::string(200, 'x') + "\"}");
}

TEST(SubsetRequest, ARepeatedMemberTakesItsLastValue) {
  EXPECT_EQ(accepted(R"({"tests":["a"],"time_share":0.2,"time_share":0.3})").subset.time_share, 0.3);
  EXPECT_EQ(accepted(R"({"tests":["a"],"time_share":7,"time_share":0.3})").subset.time_share, 0.3);
  EXPECT_FALSE(accepted(R"({"tests":["a"],"full":true,"full":null})").subset.full);
  EXPECT_EQ(body_refusal(R"({"tests":["a"],"full_every":5,"full_every":"5"})"),
            "full_every must be an integer in 0..100000, got \"5\"");
}

TEST(SubsetQuery, ReadsEveryParameter) {
  const auto q = parse_prioritize_query(params({{"confidence", "0.95"},
                                                {"confidence_cycles", "100"},
                                                {"full_every", "7"},
                                                {"full", "1"},
                                                {"full_reason", "the commit message says [qprio full]"}}));
  EXPECT_EQ(q.query.subset.confidence, 0.95);
  EXPECT_EQ(q.query.subset.confidence_cycles, 100u);
  EXPECT_EQ(q.query.subset.full_every, 7u);
  EXPECT_TRUE(q.query.subset.full);
  EXPECT_EQ(q.query.subset.full_reason, "the commit message says [qprio full]");
  EXPECT_EQ(parse_prioritize_query(params({{"time_share", "0.25"}})).query.subset.time_share, 0.25);
  EXPECT_FALSE(parse_prioritize_query(params({{"full", "false"}})).query.subset.full);
}

TEST(SubsetQuery, BadQueryParametersAreRefusedNamingThem) {
  const auto refused = [](std::vector<std::pair<std::string, std::string>> p) {
    return refusal_of([&] { parse_prioritize_query(params(std::move(p))); });
  };
  EXPECT_EQ(refused({{"time_share", "0"}}), "time_share must be a number in (0, 1], got '0'");
  EXPECT_EQ(refused({{"time_share", "nan"}}), "time_share must be a number in (0, 1], got 'nan'");
  EXPECT_EQ(refused({{"confidence", " 0.9"}}), "confidence must be a number in (0, 1], got ' 0.9'");
  EXPECT_EQ(refused({{"confidence_cycles", "5"}}), "confidence_cycles must be an integer in 10..1000, got '5'");
  EXPECT_EQ(refused({{"full_every", "-2"}}), "full_every must be an integer in 0..100000, got '-2'");
  EXPECT_EQ(refused({{"full", "yes"}}), "full must be true, false, 1 or 0, got 'yes'");
  EXPECT_EQ(refused({{"full_reason", ""}}), "full_reason must be 1 to 200 bytes of valid UTF-8");
  EXPECT_EQ(refused({{"full_every", "1"}, {"full_every", "2"}}), "full_every may be given only once");
  EXPECT_EQ(refused({{"time_budget", "60"}, {"confidence", "0.9"}}),
            "confidence cannot be combined with time_budget: give at most one of time_budget, time_share, confidence");
}

TEST(SettingsBody, ReadsFullEveryAndRefusesUnknownKeysNamingThem) {
  EXPECT_EQ(parse_settings_body(R"({"full_every": 10})").full_every, 10u);
  EXPECT_EQ(parse_settings_body(R"({"full_every": 0})").full_every, 0u);
  EXPECT_EQ(refusal_of([] { parse_settings_body(R"({"full_every": 1, "b": 2, "a": 3})"); }),
            "unknown settings: a, b (known: full_every)");
  EXPECT_EQ(refusal_of([] { parse_settings_body(R"({"full_every": 2.5})"); }),
            "full_every must be an integer in 0..100000, got 2.5");
  EXPECT_EQ(refusal_of([] { parse_settings_body(R"({"full_every": null})"); }),
            "full_every must be an integer in 0..100000, got null");
  EXPECT_EQ(refusal_of([] { parse_settings_body(R"({})"); }), "full_every is required");
  EXPECT_EQ(refusal_of([] { parse_settings_body(R"("x")"); }), "the request body must be a JSON object");
}

TEST(SubsetsQueryParams, DefaultsAndBadValues) {
  const auto d = parse_subsets_query({});
  EXPECT_EQ(d.shares, (std::vector<double>{0.1, 0.2, 0.3, 0.5}));
  EXPECT_EQ(d.cycles, 50u);
  const auto q = parse_subsets_query(params({{"shares", "0.05,1"}, {"cycles", "1000"}}));
  EXPECT_EQ(q.shares, (std::vector<double>{0.05, 1.0}));
  EXPECT_EQ(q.cycles, 1000u);
  EXPECT_EQ(refusal_of([] { parse_subsets_query(params({{"shares", "0.1,0"}})); }),
            "shares[1] must be a number in (0, 1], got '0'");
  EXPECT_EQ(refusal_of([] { parse_subsets_query(params({{"shares", ""}})); }), "shares[0] must be a number in (0, 1], got ''");
  EXPECT_EQ(refusal_of([] { parse_subsets_query(params({{"cycles", "0"}})); }), "cycles must be an integer in 1..1000, got '0'");
}

store::SubsetCycle cycle(double seconds, std::vector<double> detections) { return {seconds, std::move(detections)}; }

TEST(SubsetReport, FiguresMatchHandComputedValues) {
  // Four failing cycles. At share 0.3: the first failures at 0.1, 0.25 are caught, 0.5 and 0.9 are not.
  const std::vector<store::SubsetCycle> cycles = {cycle(100, {0.1, 0.6}), cycle(200, {0.25}), cycle(50, {0.5, 0.7, 0.8}),
                                                  cycle(10, {0.9})};
  const SubsetFigures f = subset_figures(cycles, 0.3);
  EXPECT_DOUBLE_EQ(*f.share, 0.3);
  EXPECT_DOUBLE_EQ(*f.failing_cycles_caught, 0.5);
  EXPECT_DOUBLE_EQ(*f.failures_caught, 2.0 / 7.0);
  // Seconds to the first caught failure: 10, 50, never, never: exactly half missed, the lower middle.
  EXPECT_DOUBLE_EQ(*f.median_first_failure_seconds, 50.0);
  EXPECT_DOUBLE_EQ(*f.time_saved, 0.7);
  EXPECT_DOUBLE_EQ(*f.seconds_saved, 0.7 * (100 + 200 + 50 + 10) / 4.0);
  // At 0.5: 10, 50, 25 and never -> median of 10, 25, 50, inf = (25 + 50) / 2.
  const SubsetFigures half = subset_figures(cycles, 0.5);
  EXPECT_DOUBLE_EQ(*half.failing_cycles_caught, 0.75);
  EXPECT_DOUBLE_EQ(*half.failures_caught, 3.0 / 7.0);
  EXPECT_DOUBLE_EQ(*half.median_first_failure_seconds, 37.5);
  // At 0.2 three of four are missed: no median.
  const SubsetFigures small = subset_figures(cycles, 0.2);
  EXPECT_DOUBLE_EQ(*small.failing_cycles_caught, 0.25);
  EXPECT_FALSE(small.median_first_failure_seconds.has_value());
  // A share equal to a first failure catches it.
  EXPECT_DOUBLE_EQ(*subset_figures(cycles, 0.25).failing_cycles_caught, 0.5);
  EXPECT_DOUBLE_EQ(*subset_figures(cycles, 1.0).failures_caught, 1.0);
}

TEST(SubsetReport, WithoutCyclesOnlyTheTimeSavedIsKnown) {
  const SubsetFigures f = subset_figures({}, 0.2);
  EXPECT_DOUBLE_EQ(*f.time_saved, 0.8);
  EXPECT_FALSE(f.failing_cycles_caught || f.failures_caught || f.median_first_failure_seconds || f.seconds_saved);
}

TEST(SubsetReport, FirstFailureSharesAndTheTooFewReason) {
  EXPECT_EQ(first_failure_shares(std::vector<store::SubsetCycle>{cycle(1, {0.2, 0.3}), cycle(1, {}), cycle(1, {0.7})}),
            (std::vector<double>{0.2, 0.7}));
  EXPECT_EQ(too_few_cycles_reason(7), "7 failing cycles evaluated; a confidence target needs 10");
  EXPECT_EQ(too_few_cycles_reason(1), "1 failing cycle evaluated; a confidence target needs 10");
}

}  // namespace
}  // namespace qprio::server
