// Dataset readers: each input format, auto-detection, and a malformed file per format with its line.
#include "core/replay/dataset.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <string>

#include "tests/support/paths.h"

namespace qprio::replay {
namespace {

using tcp::Verdict;

std::filesystem::path fixture(const char* name) { return testing::fixtures_dir() / "replay" / name; }

// Runs `f`, expecting a DatasetError at `line` whose message contains `words`.
template <class F>
void expect_error(F&& f, std::size_t line, const std::string& words) {
  try {
    f();
    ADD_FAILURE() << "no DatasetError thrown, expected line " << line << ": " << words;
  } catch (const DatasetError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    if (line != 0) {
      EXPECT_EQ(std::string(e.what()).rfind("line " + std::to_string(line) + ": ", 0), 0u) << e.what();
    }
  }
}

const tcp::TestResult& result(const Dataset& d, std::size_t cycle, std::size_t row) { return d.cycles.at(cycle).results.at(row); }

std::optional<double> feature(const tcp::TestResult& r, std::string_view name) {
  for (const auto& [n, v] : r.features)
    if (n == name) return v;
  return std::nullopt;
}

TEST(Format, NamesRoundTrip) {
  for (Format f : {Format::automatic, Format::tp_rl, Format::retecs, Format::csv}) EXPECT_EQ(parse_format(to_string(f)), f);
  EXPECT_FALSE(parse_format("json").has_value());
}

TEST(Format, DetectsEachHeader) {
  EXPECT_EQ(detect_format("cycle,test,verdict,duration"), Format::csv);
  EXPECT_EQ(detect_format("cycle,test,verdict,duration,loc\r\n"), Format::csv);
  EXPECT_EQ(detect_format("Id;Name;Duration;CalcPrio;LastRun;LastResults;Verdict;Cycle"), Format::retecs);
  EXPECT_EQ(detect_format("Id,Name,Duration,CalcPrio,LastRun,LastResults,Verdict,Cycle,DurationGroup,TimeGroup"),
            Format::retecs);
  EXPECT_EQ(detect_format("test_class_name,cycle_id,tests,current_failures,time,CountLine"), Format::tp_rl);
  EXPECT_FALSE(detect_format("when,what,outcome").has_value());
  EXPECT_FALSE(detect_format("").has_value());
}

TEST(TpRl, ReadsCyclesVerdictsDurationsAndCodeMetrics) {
  const Dataset d = read_dataset(fixture("tp_rl_small.csv"), Format::tp_rl);
  EXPECT_EQ(d.format, Format::tp_rl);
  EXPECT_EQ(d.rows, 7u);
  ASSERT_EQ(d.cycles.size(), 3u);
  EXPECT_EQ(d.cycles[0].id, std::string(40, 'a'));
  EXPECT_EQ(d.cycles[0].first_line, 2u);
  EXPECT_EQ(d.cycles[1].first_line, 5u);
  ASSERT_EQ(d.cycles[0].results.size(), 3u);
  EXPECT_EQ(result(d, 0, 0).test, "org/x/ATest.java");
  EXPECT_EQ(result(d, 0, 0).verdict, Verdict::passed);
  EXPECT_DOUBLE_EQ(result(d, 0, 0).duration, 0.5);
  EXPECT_EQ(result(d, 0, 1).verdict, Verdict::failed);
  EXPECT_EQ(result(d, 1, 1).verdict, Verdict::failed);  // current_failures = 2 is a count
  EXPECT_DOUBLE_EQ(result(d, 1, 1).duration, 0.3);
  EXPECT_EQ(result(d, 2, 1).test, "org/x/DTest.java");
}

TEST(TpRl, FeaturesAreTheFortyCodeMetricsNeverLabelsOrHistory) {
  const Dataset d = read_dataset(fixture("tp_rl_small.csv"), Format::tp_rl);
  const auto& features = result(d, 1, 1).features;
  EXPECT_EQ(features.size(), 40u);
  for (const char* forbidden : {"current_failures", "failures_%", "time", "failures_0", "failures_1", "failures_2",
                                "failures_3", "time_0", "time_since", "tests", "test_class_name", "cycle_id"})
    EXPECT_FALSE(feature(result(d, 1, 1), forbidden).has_value()) << forbidden;
  EXPECT_DOUBLE_EQ(*feature(result(d, 1, 1), "RatioCommentToCode"), 0.25);
  EXPECT_TRUE(feature(result(d, 1, 1), "AvgCyclomatic").has_value());
  EXPECT_TRUE(feature(result(d, 1, 1), "SumEssential").has_value());
}

TEST(TpRl, AutoDetected) { EXPECT_EQ(read_dataset(fixture("tp_rl_small.csv"), Format::automatic).format, Format::tp_rl); }

TEST(TpRl, WrongColumnCountNamesTheLine) {
  expect_error([] { read_dataset(fixture("tp_rl_wrong_column_count.csv"), Format::automatic); }, 4,
               "wrong column count: expected 52 fields as in the header, found 51");
}

TEST(TpRl, NonNumberNamesTheLineAndColumn) {
  expect_error([] { read_dataset(fixture("tp_rl_non_number.csv"), Format::tp_rl); }, 6,
               "column 'time': 'fast' is not a number");
}

TEST(TpRl, NegativeFailureCountIsRejected) {
  expect_error([] { parse_dataset("test_class_name,cycle_id,current_failures,time\nA,c1,-1,0.5\n", Format::tp_rl); }, 2,
               "'current_failures'");
}

TEST(TpRl, MissingLabelColumnIsABadHeader) {
  expect_error([] { parse_dataset("test_class_name,cycle_id,time\nA,c1,0.5\n", Format::tp_rl); }, 1,
               "bad header: the tp_rl format needs a column 'current_failures'");
}

TEST(Retecs, ReadsSemicolonFile) {
  const Dataset d = read_dataset(fixture("retecs_small.csv"), Format::retecs);
  EXPECT_EQ(d.format, Format::retecs);
  EXPECT_EQ(d.rows, 8u);
  ASSERT_EQ(d.cycles.size(), 3u);
  EXPECT_EQ(d.cycles[0].id, "1");
  ASSERT_EQ(d.cycles[1].results.size(), 4u);  // retries are kept for merge_retries
  EXPECT_EQ(result(d, 0, 0).test, "101");
  EXPECT_EQ(result(d, 0, 0).verdict, Verdict::failed);
  EXPECT_DOUBLE_EQ(result(d, 0, 0).duration, 300);
  EXPECT_EQ(result(d, 1, 1).verdict, Verdict::failed);
  EXPECT_EQ(result(d, 1, 2).verdict, Verdict::passed);
  EXPECT_TRUE(result(d, 0, 0).features.empty());
}

TEST(Retecs, CommaVariantWithQuotedListsAndExtraColumnsReadsTheSame) {
  const Dataset semi = read_dataset(fixture("retecs_small.csv"), Format::automatic);
  const Dataset comma = read_dataset(fixture("retecs_additional.csv"), Format::automatic);
  EXPECT_EQ(comma.format, Format::retecs);
  ASSERT_EQ(comma.cycles.size(), semi.cycles.size());
  for (std::size_t c = 0; c < semi.cycles.size(); ++c) {
    ASSERT_EQ(comma.cycles[c].results.size(), semi.cycles[c].results.size());
    for (std::size_t r = 0; r < semi.cycles[c].results.size(); ++r) {
      EXPECT_EQ(result(comma, c, r).test, result(semi, c, r).test);
      EXPECT_EQ(result(comma, c, r).verdict, result(semi, c, r).verdict);
      EXPECT_EQ(result(comma, c, r).duration, result(semi, c, r).duration);
      EXPECT_TRUE(result(comma, c, r).features.empty());  // DurationGroup/TimeGroup are ignored
    }
  }
}

TEST(Retecs, UnknownVerdictNamesTheLine) {
  expect_error([] { read_dataset(fixture("retecs_unknown_verdict.csv"), Format::automatic); }, 4,
               "column 'Verdict': unknown verdict '2'");
}

TEST(Retecs, UnterminatedQuoteNamesTheLine) {
  expect_error([] { read_dataset(fixture("retecs_additional_unterminated_quote.csv"), Format::automatic); }, 3,
               "unterminated quoted field");
}

TEST(Retecs, NonFiniteDurationIsRejected) {
  expect_error([] { parse_dataset("Name;Duration;Verdict;Cycle\n7;inf;0;1\n", Format::automatic); }, 2,
               "is not a finite number");
}

TEST(QprioCsv, ReadsVerdictWordsAndOptionalFeatures) {
  const Dataset d = read_dataset(fixture("qprio_small.csv"), Format::automatic);
  EXPECT_EQ(d.format, Format::csv);
  EXPECT_EQ(d.rows, 9u);
  ASSERT_EQ(d.cycles.size(), 3u);
  EXPECT_EQ(d.cycles[1].id, "c2");
  EXPECT_EQ(result(d, 0, 1).verdict, Verdict::failed);
  EXPECT_EQ(result(d, 0, 2).verdict, Verdict::skipped);
  EXPECT_EQ(result(d, 1, 3).verdict, Verdict::error);
  EXPECT_DOUBLE_EQ(result(d, 1, 1).duration, 1.25);
  EXPECT_EQ(result(d, 0, 0).features.size(), 2u);
  EXPECT_DOUBLE_EQ(*feature(result(d, 0, 0), "loc"), 120);
  EXPECT_DOUBLE_EQ(*feature(result(d, 0, 0), "churn"), 3);
  EXPECT_FALSE(feature(result(d, 0, 1), "churn").has_value());  // empty cell: not reported
  EXPECT_TRUE(result(d, 1, 3).features.empty());
}

TEST(QprioCsv, NegativeDurationNamesTheLine) {
  expect_error([] { read_dataset(fixture("qprio_negative_duration.csv"), Format::csv); }, 3,
               "column 'duration': duration '-0.5' is negative");
}

TEST(QprioCsv, UnknownVerdictNamesTheLine) {
  expect_error([] { read_dataset(fixture("qprio_unknown_verdict.csv"), Format::automatic); }, 3,
               "unknown verdict 'flaky'");
}

TEST(QprioCsv, WrongLeadingColumnsAreABadHeader) {
  expect_error([] { parse_dataset("cycle,name,verdict,duration\nc,a,passed,1\n", Format::csv); }, 1,
               "bad header: column 2 must be 'test'");
}

TEST(QprioCsv, DuplicateFeatureColumnIsABadHeader) {
  expect_error([] { parse_dataset("cycle,test,verdict,duration,x,x\nc,a,passed,1,2,3\n", Format::csv); }, 1,
               "appears twice");
}

TEST(QprioCsv, EmptyTestNameIsRejected) {
  expect_error([] { parse_dataset("cycle,test,verdict,duration\nc,,passed,1\n", Format::csv); }, 2, "empty test name");
}

TEST(QprioCsv, NonNumberFeatureIsRejected) {
  expect_error([] { parse_dataset("cycle,test,verdict,duration,loc\nc,a,passed,1,many\n", Format::csv); }, 2,
               "column 'loc': 'many' is not a number");
}

TEST(QprioCsv, CrlfBlankLinesAndBomAreAccepted) {
  const Dataset d = parse_dataset("\xEF\xBB\xBF" "cycle,test,verdict,duration\r\nc1,a,passed,1\r\n\r\nc1,b,failed,2\r\n",
                                  Format::automatic);
  EXPECT_EQ(d.rows, 2u);
  ASSERT_EQ(d.cycles.size(), 1u);
  EXPECT_EQ(result(d, 0, 1).test, "b");
}

TEST(QprioCsv, NonContiguousCycleRowsJoinTheirCycle) {
  const Dataset d = parse_dataset("cycle,test,verdict,duration\nc1,a,passed,1\nc2,a,passed,1\nc1,b,passed,1\n",
                                  Format::csv);
  ASSERT_EQ(d.cycles.size(), 2u);
  EXPECT_EQ(d.cycles[0].id, "c1");
  EXPECT_EQ(d.cycles[0].results.size(), 2u);
  EXPECT_EQ(d.cycles[1].id, "c2");
}

TEST(AnyFormat, EmptyFileIsAnError) {
  expect_error([] { read_dataset(fixture("empty.csv"), Format::automatic); }, 1, "empty file");
  expect_error([] { parse_dataset("\n\n", Format::csv); }, 1, "empty file");
}

TEST(AnyFormat, HeaderWithoutRowsIsAnError) {
  expect_error([] { parse_dataset("cycle,test,verdict,duration\n", Format::automatic); }, 1, "no data rows");
}

TEST(AnyFormat, UnknownHeaderIsAnError) {
  expect_error([] { read_dataset(fixture("unknown_header.csv"), Format::automatic); }, 1, "bad header");
}

TEST(AnyFormat, ExplicitFormatMismatchIsABadHeader) {
  expect_error([] { read_dataset(fixture("qprio_small.csv"), Format::retecs); }, 1,
               "the retecs format needs a column 'Name'");
}

TEST(AnyFormat, MissingFileIsAnErrorWithoutLine) {
  expect_error([] { read_dataset(fixture("does_not_exist.csv"), Format::automatic); }, 0, "no such file");
  expect_error([] { read_dataset(testing::fixtures_dir(), Format::automatic); }, 0, "is a directory");
}

// The shared CI histories, checked against the counts in shared/data/tp_rl/README.md.
struct Expected {
  const char* file;
  std::size_t rows, cycles, tests, failing_rows;
};

class SharedFile : public ::testing::TestWithParam<Expected> {};

TEST_P(SharedFile, MatchesTheDocumentedCounts) {
  const Expected& e = GetParam();
  const Dataset d = read_dataset(testing::shared_file(std::filesystem::path("data/tp_rl") / e.file), Format::automatic);
  EXPECT_EQ(d.rows, e.rows);
  EXPECT_EQ(d.cycles.size(), e.cycles);
  std::set<std::string> names;
  std::size_t failing = 0;
  for (const Cycle& c : d.cycles)
    for (const auto& r : c.results) {
      names.insert(r.test);
      failing += r.verdict == Verdict::failed;
    }
  EXPECT_EQ(names.size(), e.tests);
  EXPECT_EQ(failing, e.failing_rows);
}

INSTANTIATE_TEST_SUITE_P(TpRlData, SharedFile,
                         ::testing::Values(Expected{"Commons_codec.csv", 3170, 615, 56, 3},
                                           Expected{"Commons_compress.csv", 10741, 628, 140, 21},
                                           Expected{"Commons_imaging.csv", 4891, 377, 117, 2},
                                           Expected{"Commons_io.csv", 5317, 388, 107, 13},
                                           Expected{"iofrol.csv", 32260, 320, 1941, 9289},
                                           Expected{"iofrol-additional-features.csv", 32260, 320, 1941, 9289}),
                         [](const auto& info) {
                           std::string name = info.param.file;
                           name = name.substr(0, name.find('.'));
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name;
                         });

}  // namespace
}  // namespace qprio::replay
