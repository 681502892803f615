// Output formats of `qprio prioritize`: each selects exactly the given tests, checked with the
// runners' own matchers where they are on the machine (ctest), and with std::regex.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "client/duration_text.h"
#include "client/ctest_cost.h"
#include "client/order_format.h"
#include "client/test_id.h"
#include "tests/support/paths.h"

namespace qprio::client {
namespace {

namespace fs = std::filesystem;

// Names chosen to break a regex that forgets to escape, with decoys that a sloppy one would match.
const std::vector<std::string> kTricky = {"math.add", "calc(1)", "set[0]", "star*", "plus+one", "q?",
                                          "dollar$", "caret^x", "brace{2}", "pipe|bar", "io read file",
                                          "back\\slash"};
const std::vector<std::string> kDecoys = {"mathXadd", "math.addition", "xmath.add", "calc1", "set0",
                                          "sta", "starrr", "plusplusone", "q", "dollar", "pipe", "bar",
                                          "io read", "backslash", "caretx"};

TEST(CtestRegex, EcmaScriptMatchesExactlyTheNames) {
  const std::regex re(ctest_regex(kTricky), std::regex::ECMAScript);
  for (const std::string& name : kTricky) EXPECT_TRUE(std::regex_search(name, re)) << name;
  for (const std::string& name : kDecoys) EXPECT_FALSE(std::regex_search(name, re)) << name;
}

TEST(CtestRegex, EmptyListSelectsNothingSpecial) { EXPECT_EQ(ctest_regex({}), ""); }

TEST(CtestRegex, SizeLimitFollowsCMakesCompiler) {
  std::vector<std::string> names;
  for (int i = 0; i < 1000; ++i) names.push_back("some_fairly_long_test_name_number_" + std::to_string(i));
  EXPECT_TRUE(ctest_regex_fits_cmake(names));  // ctest accepted this list when measured
  for (int i = 1000; i < 1500; ++i) names.push_back("some_fairly_long_test_name_number_" + std::to_string(i));
  EXPECT_FALSE(ctest_regex_fits_cmake(names));  // ctest said "Expression too big"
}

std::string run_command(const std::string& command) {
  std::string out;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return out;
  char buffer[4096];
  while (std::size_t n = std::fread(buffer, 1, sizeof buffer, pipe)) out.append(buffer, n);
  ::pclose(pipe);
  return out;
}

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string cmake_quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '\\' || c == '"' || c == '$' || c == ';') out += '\\';
    out += c;
  }
  return out + "\"";
}

TEST(CtestRegex, RealCtestSelectsExactlyTheNames) {
  if (run_command("command -v ctest").empty()) GTEST_SKIP() << "ctest not installed";
  const fs::path dir = fs::temp_directory_path() / ("qprio-ctest-regex-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    std::ofstream cm(dir / "CMakeLists.txt");
    cm << "cmake_minimum_required(VERSION 3.21)\nproject(regex_check NONE)\nenable_testing()\n";
    for (const auto* list : {&kTricky, &kDecoys})
      for (const std::string& name : *list) cm << "add_test(NAME " << cmake_quote(name) << " COMMAND true)\n";
  }
  const std::string build = (dir / "b").string();
  run_command("cmake -S " + shell_quote(dir.string()) + " -B " + shell_quote(build) + " >/dev/null 2>&1");
  const std::string all = run_command("cd " + shell_quote(build) + " && ctest -N 2>&1");
  ASSERT_NE(all.find("Total Tests: " + std::to_string(kTricky.size() + kDecoys.size())), std::string::npos) << all;

  const std::string listed = run_command("cd " + shell_quote(build) + " && ctest -N -R " +
                                         shell_quote(ctest_regex(kTricky)) + " 2>&1");
  std::set<std::string> selected;
  std::istringstream lines(listed);
  for (std::string line; std::getline(lines, line);) {
    const std::size_t colon = line.find(": ");
    if (line.find("Test") != std::string::npos && line.find('#') != std::string::npos && colon != std::string::npos)
      selected.insert(line.substr(colon + 2));
  }
  EXPECT_EQ(selected, std::set<std::string>(kTricky.begin(), kTricky.end())) << listed;
  fs::remove_all(dir);
}

// docs/CI.md: ctest takes an order only through cost; parallel ctest starts tests in the order of
// Testing/Temporary/CTestCostData.txt, which this (documented) awk line writes from qprio's lines.
TEST(CtestCostFile, ParallelCtestStartsTestsInTheGivenOrder) {
  if (run_command("command -v ctest").empty()) GTEST_SKIP() << "ctest not installed";
  const fs::path dir = fs::temp_directory_path() / ("qprio-ctest-cost-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::vector<std::string> declared = {"alpha", "bravo", "charlie", "delta", "echo", "foxtrot"};
  const std::vector<std::string> order = {"echo", "bravo", "foxtrot", "alpha", "delta", "charlie"};
  {
    std::ofstream cm(dir / "CMakeLists.txt");
    cm << "cmake_minimum_required(VERSION 3.21)\nproject(cost_check NONE)\nenable_testing()\n";
    for (const std::string& name : declared) cm << "add_test(NAME " << name << " COMMAND true)\n";
  }
  const std::string build = (dir / "build").string();
  run_command("cmake -S " + shell_quote(dir.string()) + " -B " + shell_quote(build) + " >/dev/null 2>&1");
  {
    std::ofstream out(dir / "order.txt");
    for (const std::string& name : order) out << name << "\n";
  }
  // What the docs say to run: qprio writes (merges) the cost file itself; without a server it uses
  // the listed order as given.
  run_command("cd " + shell_quote(dir.string()) + " && env -u QPRIO_SERVER " + shell_quote(qprio::testing::qprio_binary().string()) +
              " prioritize --id-format ctest --tests-from order.txt --format ctest-regex"
              " --ctest-cost-file build/Testing/Temporary/CTestCostData.txt 2>/dev/null");
  const std::string log = run_command("cd " + shell_quote(build) + " && ctest -j2 -V 2>&1");
  std::vector<std::string> started;
  const std::regex start_line("^ *Start +[0-9]+: (\\S+)$");
  std::istringstream lines(log);
  for (std::string line; std::getline(lines, line);) {
    std::smatch m;
    if (std::regex_match(line, m, start_line)) started.push_back(m[1].str());
  }
  fs::remove_all(dir);
  EXPECT_EQ(started, order) << log;
}

TEST(GtestFilter, JoinsWithColons) {
  const std::vector<std::string> ids = {"MathTest.Adds", "Small/RangeTest.InBounds/1", "Widget.Widget"};
  EXPECT_EQ(gtest_filter(ids), "MathTest.Adds:Small/RangeTest.InBounds/1:Widget.Widget");
  EXPECT_EQ(gtest_filter({}), "");
}

TEST(GtestFilter, RealGoogleTestSelectsExactlyTheNames) {
  // This very executable is a GoogleTest binary: ask it which of its tests a filter selects.
  const std::vector<std::string> wanted = {"DurationText.Units", "CtestRegex.EmptyListSelectsNothingSpecial",
                                           "GtestFilter.JoinsWithColons"};
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  const std::string listed = run_command(shell_quote(self) + " --gtest_list_tests --gtest_filter=" +
                                         shell_quote(gtest_filter(wanted)));
  std::set<std::string> selected;
  std::string suite;
  std::istringstream lines(listed);
  for (std::string line; std::getline(lines, line);) {
    if (line.empty()) continue;
    if (line[0] != ' ') {
      suite = line.substr(0, line.find(' '));
    } else {
      const std::size_t start = line.find_first_not_of(' ');
      selected.insert(suite + line.substr(start, line.find(' ', start) - start));
    }
  }
  EXPECT_EQ(selected, std::set<std::string>(wanted.begin(), wanted.end())) << listed;
}

TEST(MavenSelector, GroupsMethodsByClassInOrder) {
  const std::vector<std::string> ids = {"com.example.CalculatorTest.dividesByZero", "com.example.io.FileTest.reads",
                                        "com.example.CalculatorTest.parsesLocale(String)[2]",
                                        "com.example.CalculatorTest.parsesLocale(String)[3]",
                                        "com.example.Outer$InnerTest.works[0]"};
  EXPECT_EQ(maven_selector(ids),
            "com/example/CalculatorTest.java#dividesByZero+parsesLocale,com/example/io/FileTest.java#reads,"
            "com/example/Outer$InnerTest.java#works");
}

TEST(PytestLines, ConvertsCanonicalIdsAndKeepsNodeIds) {
  const FileExists exists = [](const std::string& p) { return p == "tests/unit/test_parser.py"; };
  const std::vector<std::string> canonical = {"tests.unit.test_parser.TestTokenizer.test_raises_on_none",
                                              "tests.unit.test_parser.test_doubles[1.5-3.0]"};
  EXPECT_EQ(pytest_lines(canonical, IdFormat::canonical, exists),
            "tests/unit/test_parser.py::TestTokenizer::test_raises_on_none\n"
            "tests/unit/test_parser.py::test_doubles[1.5-3.0]\n");
  const std::vector<std::string> node_ids = {"tests/unit/test_parser.py::test_doubles[2-5]"};
  EXPECT_EQ(pytest_lines(node_ids, IdFormat::pytest, exists), "tests/unit/test_parser.py::test_doubles[2-5]\n");
}

TEST(RenderOrder, EveryFormatEndsWithNewlineUnlessEmpty) {
  const std::vector<std::string> ids = {"a", "b"};
  EXPECT_EQ(render_order(OrderFormat::lines, ids, IdFormat::canonical, {}), "a\nb\n");
  EXPECT_EQ(render_order(OrderFormat::gtest_filter, ids, IdFormat::canonical, {}), "a:b\n");
  EXPECT_EQ(render_order(OrderFormat::ctest_regex, ids, IdFormat::canonical, {}), "^(a|b)$\n");
  for (const OrderFormat f : {OrderFormat::lines, OrderFormat::gtest_filter, OrderFormat::ctest_regex,
                              OrderFormat::pytest, OrderFormat::maven})
    EXPECT_EQ(render_order(f, {}, IdFormat::canonical, {}), "");
}

TEST(OrderFormatNames, ParseExactlyTheDocumentedNames) {
  EXPECT_EQ(parse_order_format("gtest-filter"), OrderFormat::gtest_filter);
  EXPECT_EQ(parse_order_format("ctest-regex"), OrderFormat::ctest_regex);
  EXPECT_EQ(parse_order_format("maven"), OrderFormat::maven);
  EXPECT_FALSE(parse_order_format("gtest_filter").has_value());
  EXPECT_EQ(parse_id_format("pytest"), IdFormat::pytest);
  EXPECT_FALSE(parse_id_format("junit").has_value());
}

TEST(DurationText, Units) {
  EXPECT_DOUBLE_EQ(*parse_duration_seconds("90s"), 90.0);
  EXPECT_DOUBLE_EQ(*parse_duration_seconds("10m"), 600.0);
  EXPECT_DOUBLE_EQ(*parse_duration_seconds("1h"), 3600.0);
  EXPECT_DOUBLE_EQ(*parse_duration_seconds("1h30m"), 5400.0);
  EXPECT_DOUBLE_EQ(*parse_duration_seconds("1.5h"), 5400.0);
  EXPECT_DOUBLE_EQ(*parse_duration_seconds("45"), 45.0);
  EXPECT_DOUBLE_EQ(*parse_duration_seconds("2m30s"), 150.0);
  // As the docs say: bare seconds including 0, and milliseconds.
  EXPECT_DOUBLE_EQ(*parse_duration_seconds("0"), 0.0);
  EXPECT_DOUBLE_EQ(*parse_duration_seconds("0s"), 0.0);
  EXPECT_DOUBLE_EQ(*parse_duration_seconds("500ms"), 0.5);
  EXPECT_DOUBLE_EQ(*parse_duration_seconds("1m30s250ms"), 90.25);
  EXPECT_DOUBLE_EQ(*parse_duration_seconds("0.5"), 0.5);
}

TEST(DurationText, RejectsMalformed) {
  for (const char* bad : {"", "-5s", "10x", "m", "1h30", "30m1h", "1m1m", "nan", "inf", "1e3s", "5ms1s", "5msx", "1s1ms1", "ms"})
    EXPECT_FALSE(parse_duration_seconds(bad).has_value()) << bad;
}

TEST(CtestCost, MergeKeepsCtestsFailedSectionAndRuns) {
  const std::string existing = "a 4 0.5\nb 2 7.25\nother 3 1.5\n---\nb\nwith space\n";
  const CostMerge merge = merge_ctest_cost(existing, std::vector<std::string>{"b", "a", "new", "with space"});
  EXPECT_EQ(merge.text,
            "a 4 1000003\nb 2 1000004\nother 3 1.5\nnew 1 1000002\n---\nb\nwith space\n");
  EXPECT_EQ(merge.unorderable, (std::vector<std::string>{"with space"}));
  EXPECT_EQ(merge_ctest_cost("", std::vector<std::string>{"x"}).text, "x 1 1000001\n---\n");
}

TEST(TestIds, ValueParameterisedGoogleTestNamesAreStableAcrossBuilds) {
  EXPECT_EQ(strip_gtest_param_comment("Suite/Fixture.Test/0  # GetParam() = 40-byte object <0B-DD>"),
            "Suite/Fixture.Test/0");
  EXPECT_EQ(strip_gtest_param_comment("Typed/0.Test  # TypeParam = int"), "Typed/0.Test");
  EXPECT_EQ(strip_gtest_param_comment("Plain.Test"), "Plain.Test");
  CtestIdNormalizer build1, build2;
  EXPECT_EQ(build1("Values/Param.Positive/40-byte object <B7-30 E5-6E>"), "Values/Param.Positive/40-byte object #1");
  EXPECT_EQ(build1("Values/Param.Positive/40-byte object <B9-30 E5-6E>"), "Values/Param.Positive/40-byte object #2");
  EXPECT_EQ(build2("Values/Param.Positive/40-byte object <01-02 03-04>"), "Values/Param.Positive/40-byte object #1");
  EXPECT_EQ(build1("Range/Numbers.Small/1"), "Range/Numbers.Small/1");
  EXPECT_EQ(build1("a name <not bytes>"), "a name <not bytes>");
  EXPECT_TRUE(CtestIdNormalizer::has_byte_dump("X/Y.Z/8-byte object <00-01>"));
  EXPECT_FALSE(CtestIdNormalizer::has_byte_dump("X/Y.Z/1"));
}

TEST(CtestRegex, AStableParameterIdMatchesThatTestWithAnyBytes) {
  const std::vector<std::string> ids = {"Values/Param.Positive/40-byte object #2", "Plain.Test"};
  const std::regex re(ctest_regex(ids), std::regex::ECMAScript);
  EXPECT_TRUE(std::regex_search(std::string("Values/Param.Positive/40-byte object <B7-30 E5-6E 00-00>"), re));
  EXPECT_TRUE(std::regex_search(std::string("Plain.Test"), re));
  EXPECT_FALSE(std::regex_search(std::string("Values/Param.Other/40-byte object <B7-30>"), re));
  EXPECT_FALSE(std::regex_search(std::string("Values/Param.Positive/40-byte object #2"), re));
}

TEST(GtestFilter, TooLongForOneArgumentIsDetected) {
  std::vector<std::string> names(2000, std::string(60, 'x'));
  EXPECT_TRUE(gtest_filter_fits_argument(names));
  names.resize(2200, std::string(60, 'x'));
  EXPECT_FALSE(gtest_filter_fits_argument(names));
}

TEST(PytestIds, TheGuessDoesNotNeedTheFileSystem) {
  // A module named with a capital letter, guessed without looking at any directory.
  EXPECT_EQ(pytest_node_id("tests.Widget_test", "test_widget", {}), "tests/Widget_test.py::test_widget");
  EXPECT_EQ(pytest_node_id("tests.Widget_test.TestWidget", "test_m", {}), "tests/Widget_test.py::TestWidget::test_m");
}

}  // namespace
}  // namespace qprio::client
