// The subset a prioritize call asks for, as the CLI reads it (client/subset_request.h): shares,
// confidence targets, full-run triggers, the request fields and the one line that says what qpriod
// selected; the --tests-from reader's warning on lines that cannot be ids (client/test_list.h); and
// the `qprio subsets` table (client/subsets_report.h). Every malformed value has its own test.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sstream>
#include <string>
#include <vector>

#include "client/subset_request.h"
#include "client/subsets_report.h"
#include "client/test_list.h"

namespace qprio::client {
namespace {

TEST(SubsetShare, PercentAndFractionBecomeAShare) {
  EXPECT_DOUBLE_EQ(*parse_share("90%", true), 0.9);
  EXPECT_DOUBLE_EQ(*parse_share("0.9", true), 0.9);
  EXPECT_DOUBLE_EQ(*parse_share("100%", true), 1.0);
  EXPECT_DOUBLE_EQ(*parse_share("0.5%", false), 0.005);
  EXPECT_DOUBLE_EQ(*parse_share("1", true), 1.0);
}

TEST(SubsetShare, ZeroOverOneHundredPercentAndGarbageAreRefused) {
  for (const char* bad : {"0%", "0", "101%", "1.5", "-10%", "%", "", "90", "abc", "nan%", "1e-1", "90 %", "0x1%"})
    EXPECT_FALSE(parse_share(bad, true).has_value()) << bad;
  EXPECT_FALSE(parse_share("0.2", false).has_value()) << "a time budget's share is written with %";
}

TEST(SubsetTimeBudget, ADurationIsSecondsAndAPercentIsAShare) {
  EXPECT_DOUBLE_EQ(*parse_time_budget("10m")->seconds, 600.0);
  EXPECT_FALSE(parse_time_budget("10m")->share);
  EXPECT_DOUBLE_EQ(*parse_time_budget("20%")->share, 0.2);
  EXPECT_FALSE(parse_time_budget("20%")->seconds);
  EXPECT_DOUBLE_EQ(*parse_time_budget("0")->seconds, 0.0);
}

TEST(SubsetTimeBudget, MalformedBudgetIsRefused) {
  for (const char* bad : {"soon", "0%", "120%", "20 %", "%", "", "-1s"}) EXPECT_FALSE(parse_time_budget(bad)) << bad;
}

TEST(SubsetFullEvery, IntegersInRangeOnly) {
  EXPECT_EQ(*parse_full_every("0"), 0);
  EXPECT_EQ(*parse_full_every("5"), 5);
  EXPECT_EQ(*parse_full_every("100000"), 100000);
  for (const char* bad : {"-1", "100001", "5.0", "x", "", " 5", "1e3"}) EXPECT_FALSE(parse_full_every(bad)) << bad;
}

TEST(SubsetFullRun, QprioFullOrTheCommitMessageSaySo) {
  EXPECT_EQ(*full_run_reason("1", std::nullopt), "QPRIO_FULL=1");
  EXPECT_EQ(*full_run_reason("true", std::nullopt), "QPRIO_FULL=true");
  EXPECT_EQ(*full_run_reason(nullptr, std::string("fix: cache\n\n[qprio full]\n")),
            "the commit message says [qprio full]");
  EXPECT_FALSE(full_run_reason("0", std::string("fix")));
  EXPECT_FALSE(full_run_reason("", std::nullopt));
  EXPECT_FALSE(full_run_reason(nullptr, std::nullopt)) << "git failed: no full run";
}

TEST(SubsetFields, TheRequestCarriesWhatWasAskedAndAShardedBudgetIsEachJobs) {
  SubsetRequest request;
  request.time_budget = 30.0;
  request.full_every = 5;
  request.full_reason = "QPRIO_FULL=1";
  const nlohmann::json fields = subset_fields(request, 4);
  EXPECT_EQ(fields, nlohmann::json::parse(
                        R"({"time_budget": 120.0, "full_every": 5, "full": true, "full_reason": "QPRIO_FULL=1"})"));
  SubsetRequest confidence;
  confidence.confidence = 0.9;
  EXPECT_EQ(subset_fields(confidence, 4), nlohmann::json::parse(R"({"confidence": 0.9})")) << "a share is not scaled";
  EXPECT_EQ(subset_fields(SubsetRequest{}), nlohmann::json::object());
}

TEST(SubsetSelection, TheAnswersSelectedIsClampedAndNeverZero) {
  EXPECT_EQ(answered_selection(nlohmann::json::parse(R"({"selected": 3})"), 10), 3u);
  EXPECT_EQ(answered_selection(nlohmann::json::parse(R"({"selected": 30})"), 10), 10u);
  EXPECT_EQ(answered_selection(nlohmann::json::parse(R"({"selected": 0})"), 10), 1u);
  EXPECT_EQ(answered_selection(nlohmann::json::parse(R"({"selected": 0})"), 0), 0u);
  EXPECT_FALSE(answered_selection(nlohmann::json::parse(R"({"order": []})"), 10));
  EXPECT_FALSE(answered_selection(nlohmann::json::parse(R"({"selected": -1})"), 10));
  EXPECT_FALSE(answered_selection(nlohmann::json::parse(R"({"selected": "3"})"), 10));
}

TEST(SubsetSelection, TheLineSaysWhatTheSubsetRestsOn) {
  SubsetRequest confidence;
  confidence.confidence = 0.9;
  const auto answer = nlohmann::json::parse(
      R"({"subset": {"confidence": 0.9, "cycles": 50, "share": 0.23, "expected_seconds": 12, "total_expected_seconds": 52}})");
  EXPECT_EQ(describe_selection(confidence, answer, 41, 400),
            "confidence 90% over 50 failing cycles -> 23% of the expected time, 41 of 400 tests");
  const auto reason = nlohmann::json::parse(
      R"({"subset": {"confidence": 0.9, "cycles": 50, "share": 1, "reason": "7 failing cycles evaluated; a confidence target needs 10"}})");
  EXPECT_EQ(describe_selection(confidence, reason, 400, 400),
            "confidence 90% over 50 failing cycles: everything selected: 7 failing cycles evaluated; a confidence "
            "target needs 10 (400 of 400 tests)");
  SubsetRequest share;
  share.time_share = 0.2;
  EXPECT_EQ(describe_selection(share, nlohmann::json::parse(R"({"subset": {"time_share": 0.2, "share": 0.195}})"), 3, 17,
                               "test files"),
            "time share 20% -> 19.5% of the expected time, 3 of 17 test files");
  SubsetRequest budget;
  budget.time_budget = 0;
  EXPECT_EQ(describe_selection(budget, nlohmann::json::parse(R"({"subset": {"time_budget": 0, "share": 0.01, "forced_first": true}})"), 1, 17),
            "time budget 0 s -> 1% of the expected time, 1 of 17 tests (nothing fitted: the first one is taken so "
            "the run is not empty)");
  // An older qpriod: no "subset", only the prefix "selected".
  EXPECT_EQ(describe_selection(budget, nlohmann::json::parse(R"({"selected": 1})"), 1, 17), "time budget 0 s -> 1 of 17 tests");
}

TEST(SubsetSelection, AFullRunSaysWhyAndNothingAskedSaysNothing) {
  const auto full = nlohmann::json::parse(R"({"full_run": true, "full_run_reason": "every 5th cycle runs everything"})");
  EXPECT_EQ(describe_selection(SubsetRequest{}, full, 17, 17), "full run: every 5th cycle runs everything (17 tests)");
  EXPECT_EQ(describe_selection(SubsetRequest{}, nlohmann::json::parse(R"({"order": []})"), 17, 17), "");
}

TestList list_of(const std::string& text, IdFormat format) {
  std::istringstream in(text);
  return read_test_list(in, format);
}

TEST(TestListWarning, PytestsCollectSummaryLineIsNotSentAndNamed) {
  // What `pytest --collect-only -q` prints.
  const TestList list =
      list_of("tests/test_a.py::test_one\ntests/test_a.py::test_two[x y]\n\n2 tests collected in 0.02s\n", IdFormat::pytest);
  EXPECT_EQ(list.tests, (std::vector<std::string>{"tests/test_a.py::test_one", "tests/test_a.py::test_two[x y]"}));
  EXPECT_EQ(list.warning("tests.txt", IdFormat::pytest),
            "tests.txt line 4 (\"2 tests collected in 0.02s\") cannot be a test id of --id-format pytest: a runner's "
            "summary line, not a test; and 1 blank line (line 3); not sent");
}

TEST(TestListWarning, BlankAndWhitespaceLinesAreWarnedOnce) {
  const TestList list = list_of("a.b\n   \n\t\r\nc.d\r\n", IdFormat::canonical);
  EXPECT_EQ(list.tests, (std::vector<std::string>{"a.b", "c.d"}));
  EXPECT_EQ(list.warning("-", IdFormat::canonical), "-: 2 blank lines (first: line 2); not sent");
}

TEST(TestListWarning, ALineThatIsNoNodeIdIsNotSentForPytest) {
  const TestList list = list_of("tests/test_a.py::t\nrootdir: /src\ntests/test_broken.py\n", IdFormat::pytest);
  EXPECT_EQ(list.tests, (std::vector<std::string>{"tests/test_a.py::t", "tests/test_broken.py"}));
  EXPECT_EQ(list.rejected, 1u);
  EXPECT_EQ(list.first_rejected_line, 2u);
}

TEST(TestListWarning, AGtestLineWithBlanksOrWithoutASuiteIsNotSent) {
  const TestList list = list_of("Math.Adds\nRunning main() from gtest_main.cc\nNoSuite\n", IdFormat::gtest);
  EXPECT_EQ(list.tests, (std::vector<std::string>{"Math.Adds"}));
  EXPECT_EQ(list.rejected, 2u);
}

TEST(TestListWarning, CtestNamesWithBlanksAreIdsButItsSummaryIsNot) {
  const TestList list = list_of("io read file\nTotal Tests: 1\n", IdFormat::ctest);
  EXPECT_EQ(list.tests, (std::vector<std::string>{"io read file"}));
  EXPECT_EQ(list.rejected, 1u);
  EXPECT_EQ(list_of("a\nb\n", IdFormat::ctest).warning("x", IdFormat::ctest), "") << "nothing left out, no warning";
}

TEST(SubsetsReport, ShareListsParseAndBadOnesAreRefused) {
  EXPECT_EQ(*parse_share_list("0.1,20%,0.5"), (std::vector<double>{0.1, 0.2, 0.5}));
  for (const char* bad : {"", "0.1,", ",0.1", "0", "1.5", "0.1;0.2", "x"}) EXPECT_FALSE(parse_share_list(bad)) << bad;
  std::string many = "0.1";
  for (int i = 0; i < 20; ++i) many += ",0.1";
  EXPECT_FALSE(parse_share_list(many)) << "more than 20 shares";
}

TEST(SubsetsReport, TheTableHasARowPerShareAndPerConfidenceTarget) {
  const auto report = nlohmann::json::parse(R"({"project": "p", "cycles": 37, "requested_cycles": 50,
    "shares": [{"share": 0.1, "failing_cycles_caught": 0.62, "failures_caught": 0.41, "median_first_failure_seconds": 12.3,
                "time_saved": 0.9, "seconds_saved": 123.4}],
    "confidence": [{"confidence": 0.9, "share": 0.14, "failing_cycles_caught": 0.9, "failures_caught": 0.7,
                    "median_first_failure_seconds": null, "time_saved": 0.86, "seconds_saved": 100}]})");
  EXPECT_EQ(subsets_table(report),
            "project p: 37 failing cycles (the last 50 asked for)\n"
            "subset                cycles caught   failures caught  median first failure  time saved  seconds saved\n"
            "share 10%             62%             41%              12.3 s                90%         123.4 s\n"
            "confidence 90% -> 14% 90%             70%              -                     86%         100 s\n");
  EXPECT_THROW(subsets_table(nlohmann::json::parse(R"({"error": 1})")), std::invalid_argument);
}

}  // namespace
}  // namespace qprio::client
