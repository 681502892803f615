// JUnit parsing, test ids and the record body, on real-looking reports of each runner.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>

#include "client/cycle_upload.h"
#include "client/junit_report.h"
#include "client/test_id.h"
#include "tests/support/paths.h"

namespace qprio::client {
namespace {

namespace fs = std::filesystem;
using tcp::Verdict;

fs::path fixture(const std::string& name) { return qprio::testing::fixtures_dir() / "junit" / name; }

// id -> verdict for a report under one id format.
std::map<std::string, Verdict> verdicts(const JunitReport& report, IdFormat format = IdFormat::canonical,
                                        const FileExists& exists = {}) {
  std::map<std::string, Verdict> out;
  for (const JunitCase& c : report.cases) out[make_test_id(format, c.identity, exists)] = c.verdict;
  return out;
}

const JunitCase& find_case(const JunitReport& report, const std::string& name) {
  for (const JunitCase& c : report.cases)
    if (c.identity.name == name) return c;
  throw std::runtime_error("no case " + name);
}

TEST(JunitReport, PytestXunit2) {
  const JunitReport report = parse_junit_file(fixture("pytest.xml"));
  ASSERT_EQ(report.cases.size(), 9u);
  const auto v = verdicts(report);
  EXPECT_EQ(v.at("tests.unit.test_parser.test_parses_empty"), Verdict::passed);
  EXPECT_EQ(v.at("tests.unit.test_parser.test_doubles[2-5]"), Verdict::failed);
  EXPECT_EQ(v.at("tests.unit.test_parser.test_database"), Verdict::skipped);
  EXPECT_EQ(v.at("tests.unit.test_parser.test_known_bug"), Verdict::skipped);  // xfail
  EXPECT_EQ(v.at("tests.unit.test_parser.TestTokenizer.test_raises_on_none"), Verdict::failed);
  EXPECT_EQ(v.at("tests.unit.test_parser.TestTokenizer.TestNested.test_inner"), Verdict::passed);
  EXPECT_EQ(v.at("tests.unit.test_parser.test_uses_broken"), Verdict::error);  // fixture setup error
  EXPECT_DOUBLE_EQ(find_case(report, "test_doubles[2-5]").duration, 0.012);
}

TEST(JunitReport, PytestNodeIdsFromXunit2NeedTheFileSystem) {
  const JunitReport report = parse_junit_file(fixture("pytest.xml"));
  const FileExists exists = [](const std::string& p) { return p == "tests/unit/test_parser.py"; };
  const auto v = verdicts(report, IdFormat::pytest, exists);
  // Exactly what `pytest --collect-only -q` printed for this suite.
  const std::set<std::string> collected = {
      "tests/unit/test_parser.py::test_parses_empty",
      "tests/unit/test_parser.py::test_doubles[1.5-3.0]",
      "tests/unit/test_parser.py::test_doubles[2-5]",
      "tests/unit/test_parser.py::test_database",
      "tests/unit/test_parser.py::test_known_bug",
      "tests/unit/test_parser.py::TestTokenizer::test_splits_words",
      "tests/unit/test_parser.py::TestTokenizer::test_raises_on_none",
      "tests/unit/test_parser.py::TestTokenizer::TestNested::test_inner",
      "tests/unit/test_parser.py::test_uses_broken"};
  std::set<std::string> ids;
  for (const auto& [id, verdict] : v) ids.insert(id);
  EXPECT_EQ(ids, collected);
}

TEST(JunitReport, PytestNodeIdsWithoutTheFileFallBackToClassCase) {
  // No file system: upper-case components are classes, the rest is the module path.
  EXPECT_EQ(pytest_node_id("tests.unit.test_parser.TestTokenizer.TestNested", "test_inner", {}),
            "tests/unit/test_parser.py::TestTokenizer::TestNested::test_inner");
  EXPECT_EQ(pytest_node_id("tests.unit.test_parser", "test_doubles[1.5-3.0]", {}),
            "tests/unit/test_parser.py::test_doubles[1.5-3.0]");
  // The file system wins over the heuristic (a module named with a capital letter).
  const FileExists exists = [](const std::string& p) { return p == "pkg/Legacy.py"; };
  EXPECT_EQ(pytest_node_id("pkg.Legacy.TestOld", "test_a", exists), "pkg/Legacy.py::TestOld::test_a");
}

TEST(JunitReport, PytestXunit1UsesTheFileAttribute) {
  const JunitReport report = parse_junit_file(fixture("pytest-xunit1.xml"));
  const auto v = verdicts(report, IdFormat::pytest, {});  // no file system needed
  EXPECT_EQ(v.at("tests/unit/test_parser.py::TestTokenizer::TestNested::test_inner"), Verdict::passed);
  EXPECT_EQ(v.at("tests/unit/test_parser.py::test_doubles[2-5]"), Verdict::failed);
  EXPECT_EQ(v.size(), 9u);
  // The canonical id does not depend on the junit family.
  EXPECT_EQ(verdicts(report), verdicts(parse_junit_file(fixture("pytest.xml"))));
}

TEST(JunitReport, GoogleTest) {
  const JunitReport report = parse_junit_file(fixture("gtest.xml"));
  ASSERT_EQ(report.cases.size(), 9u);
  const auto v = verdicts(report, IdFormat::gtest);
  EXPECT_EQ(v.at("MathTest.Adds"), Verdict::passed);
  EXPECT_EQ(v.at("MathTest.Divides"), Verdict::failed);
  EXPECT_EQ(v.at("MathTest.DISABLED_Slow"), Verdict::skipped);         // status="notrun" result="suppressed"
  EXPECT_EQ(v.at("IoTest.SkipsWithoutNetwork"), Verdict::skipped);     // result="skipped"
  EXPECT_EQ(v.at("Widget.Widget"), Verdict::passed);
  EXPECT_EQ(v.at("Small/RangeTest.InBounds/1"), Verdict::failed);
  EXPECT_EQ(v.at("TypedTest/1.DefaultIsZero"), Verdict::passed);
  EXPECT_DOUBLE_EQ(find_case(report, "Widget").duration, 0.02);
  // Canonical drops a classname equal to the name; the gtest format never does.
  EXPECT_EQ(verdicts(report).count("Widget"), 1u);
}

TEST(JunitReport, Ctest) {
  const JunitReport report = parse_junit_file(fixture("ctest.xml"));
  ASSERT_EQ(report.cases.size(), 6u);
  const auto v = verdicts(report);
  EXPECT_EQ(v.at("math.add"), Verdict::passed);
  EXPECT_EQ(v.at("math.div"), Verdict::failed);
  EXPECT_EQ(v.at("io read file"), Verdict::passed);
  EXPECT_EQ(v.at("skipper"), Verdict::skipped);       // SKIP_RETURN_CODE
  EXPECT_EQ(v.at("disabled_one"), Verdict::skipped);  // status="disabled", no <skipped>
  EXPECT_EQ(v.at("missing_exe"), Verdict::skipped);
  EXPECT_EQ(verdicts(report), verdicts(report, IdFormat::ctest));
}

TEST(JunitReport, MavenSurefireReruns) {
  const JunitReport report = parse_junit_file(fixture("TEST-com.example.CalculatorTest.xml"));
  ASSERT_EQ(report.cases.size(), 5u);
  const auto v = verdicts(report);
  EXPECT_EQ(v.at("com.example.CalculatorTest.addsTwoNumbers"), Verdict::passed);
  EXPECT_EQ(v.at("com.example.CalculatorTest.dividesByZero"), Verdict::failed);
  EXPECT_EQ(v.at("com.example.CalculatorTest.loadsRemoteRates"), Verdict::passed);
  EXPECT_EQ(v.at("com.example.CalculatorTest.parsesLocale(String)[2]"), Verdict::error);
  EXPECT_EQ(v.at("com.example.CalculatorTest.roundsHalfEven"), Verdict::skipped);
  const JunitCase& flaky = find_case(report, "loadsRemoteRates");
  EXPECT_TRUE(flaky.flaky);
  EXPECT_EQ(flaky.flaky_failed_runs.size(), 1u);
  const JunitCase& rerun = find_case(report, "dividesByZero");
  EXPECT_FALSE(rerun.flaky);
  EXPECT_EQ(rerun.rerun_failed_runs.size(), 2u);
}

TEST(JunitReport, JestJunit) {
  const auto v = verdicts(parse_junit_file(fixture("jest-junit.xml")));
  ASSERT_EQ(v.size(), 5u);
  EXPECT_EQ(v.at("cart adds an item"), Verdict::passed);  // classname == name: the name alone
  EXPECT_EQ(v.at("cart applies a discount code"), Verdict::failed);
  EXPECT_EQ(v.at("cart checks out with PayPal"), Verdict::skipped);
}

TEST(JunitReport, GoJunitReport) {
  const JunitReport report = parse_junit_file(fixture("go-junit-report.xml"));
  const auto v = verdicts(report);
  ASSERT_EQ(v.size(), 5u);
  EXPECT_EQ(v.at("example.com/shop/cart.TestDiscount/ten_percent"), Verdict::failed);
  EXPECT_EQ(v.at("example.com/shop/cart.TestCheckoutPayPal"), Verdict::skipped);
  EXPECT_EQ(v.at("example.com/shop/price.[setup failed]"), Verdict::error);
  // go test -run takes bare names: the ctest id format is the test name alone.
  EXPECT_EQ(verdicts(report, IdFormat::ctest).count("TestAddItem"), 1u);
}

TEST(JunitReport, NestedSuitesInDocumentOrder) {
  const JunitReport report = parse_junit_file(fixture("nested-suites.xml"));
  ASSERT_EQ(report.cases.size(), 4u);
  EXPECT_EQ(report.cases[0].identity.name, "first");
  EXPECT_EQ(report.cases[1].identity.name, "second");
  EXPECT_EQ(report.cases[1].verdict, Verdict::error);
  EXPECT_EQ(report.cases[2].identity.name, "third");
  EXPECT_DOUBLE_EQ(report.cases[2].duration, 3000.5);  // "3,000.5" as old Surefire wrote it
  EXPECT_EQ(report.cases[3].identity.name, "fourth");
  EXPECT_DOUBLE_EQ(report.cases[3].duration, 0.0);  // unparsable time...
  ASSERT_EQ(report.warnings.size(), 1u);             // ...is said, naming the file, the test and the text
  EXPECT_NE(report.warnings[0].find("nested-suites.xml"), std::string::npos) << report.warnings[0];
  EXPECT_NE(report.warnings[0].find("'fourth'"), std::string::npos) << report.warnings[0];
  EXPECT_NE(report.warnings[0].find("not-a-number"), std::string::npos) << report.warnings[0];
}

TEST(JunitSeconds, PlainDecimalsAndExponents) {
  EXPECT_EQ(parse_junit_seconds("0.012"), 0.012);
  EXPECT_EQ(parse_junit_seconds("3"), 3.0);
  EXPECT_EQ(parse_junit_seconds(" 2.5 "), 2.5);
  EXPECT_EQ(parse_junit_seconds("1e-3"), 0.001);
  EXPECT_EQ(parse_junit_seconds(".5"), 0.5);
}

TEST(JunitSeconds, DecimalCommaIsNotATenfoldTime) {
  EXPECT_EQ(parse_junit_seconds("1,5"), 1.5);  // was read as 15
  EXPECT_EQ(parse_junit_seconds("0,012"), 0.012);
  EXPECT_EQ(parse_junit_seconds("1.234,5"), 1234.5);  // dot groups, comma decimals
}

TEST(JunitSeconds, CommaGroupsBeforeADecimalDot) {
  EXPECT_EQ(parse_junit_seconds("3,000.5"), 3000.5);
  EXPECT_EQ(parse_junit_seconds("1,234,567.25"), 1234567.25);
}

TEST(JunitSeconds, WhatIsNotANumberOfSecondsIsRefused) {
  for (const char* text : {"", "abc", "1.5s", "-1", "inf", "nan", "0x10", "1e999", "1,2,3", "12,34.5", "1,5.5.5",
                           "1.23,4", "1,", ",5", "1..5", "--1"}) {
    EXPECT_EQ(parse_junit_seconds(text), std::nullopt) << text;
  }
}

TEST(JunitReport, UnreadableTimeOfARerunIsWarnedToo) {
  const JunitReport report = parse_junit_text(
      "<testsuite><testcase classname=\"S\" name=\"a\" time=\"1,5\"><flakyFailure time=\"soon\"/></testcase>"
      "<testcase classname=\"S\" name=\"b\"/></testsuite>",
      "reruns.xml");
  ASSERT_EQ(report.cases.size(), 2u);
  EXPECT_DOUBLE_EQ(report.cases[0].duration, 1.5);
  ASSERT_EQ(report.cases[0].flaky_failed_runs.size(), 1u);
  EXPECT_DOUBLE_EQ(report.cases[0].flaky_failed_runs[0], 0.0);
  EXPECT_DOUBLE_EQ(report.cases[1].duration, 0.0);  // absent: no warning, many runners omit it
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_NE(report.warnings[0].find("soon"), std::string::npos) << report.warnings[0];
}

TEST(JunitReport, DeeplyNestedSuitesDoNotRecurse) {
  std::string xml = "<testsuites>";
  for (int i = 0; i < 100000; ++i) xml += "<testsuite>";
  xml += "<testcase name=\"deep\"/>";
  for (int i = 0; i < 100000; ++i) xml += "</testsuite>";
  xml += "</testsuites>";
  try {
    const JunitReport report = parse_junit_text(xml, "deep.xml");
    ASSERT_EQ(report.cases.size(), 1u);
  } catch (const ReportError& e) {
    // pugixml may refuse the depth itself; either way the process survives and names the file.
    EXPECT_NE(std::string(e.what()).find("deep.xml"), std::string::npos);
  }
}

TEST(JunitReport, MalformedXmlNamesTheFileAndLine) {
  try {
    parse_junit_file(fixture("malformed.xml"));
    FAIL() << "malformed XML was accepted";
  } catch (const ReportError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("malformed.xml"), std::string::npos) << message;
    EXPECT_NE(message.find("line "), std::string::npos) << message;
  }
}

TEST(JunitReport, DoctypeWithExternalEntityIsRefused) {
  try {
    parse_junit_file(fixture("doctype-external-entity.xml"));
    FAIL() << "a DOCTYPE was accepted";
  } catch (const ReportError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("doctype-external-entity.xml"), std::string::npos) << message;
    EXPECT_NE(message.find("DOCTYPE"), std::string::npos) << message;
    EXPECT_EQ(message.find("root:"), std::string::npos) << "entity content leaked: " << message;
  }
}

TEST(JunitReport, InternalEntityBombIsRefused) {
  const std::string xml =
      "<?xml version=\"1.0\"?><!DOCTYPE lolz [<!ENTITY lol \"lol\"><!ENTITY lol2 \"&lol;&lol;&lol;&lol;\">]>"
      "<testsuite><testcase name=\"&lol2;\"/></testsuite>";
  EXPECT_THROW(parse_junit_text(xml, "bomb.xml"), ReportError);
}

TEST(JunitReport, UndeclaredEntityStaysLiteral) {
  const JunitReport report = parse_junit_text("<testsuite><testcase name=\"a&amp;b&x;\"/></testsuite>", "e.xml");
  ASSERT_EQ(report.cases.size(), 1u);
  EXPECT_EQ(report.cases[0].identity.name, "a&b&x;");
}

TEST(JunitReport, WrongRootIsRefused) {
  try {
    parse_junit_file(fixture("not-junit.xml"));
    FAIL();
  } catch (const ReportError& e) {
    EXPECT_NE(std::string(e.what()).find("<coverage>"), std::string::npos) << e.what();
  }
}

TEST(JunitReport, MissingFileNamesTheFile) {
  try {
    parse_junit_file(fixture("no-such-report.xml"));
    FAIL();
  } catch (const ReportError& e) {
    EXPECT_NE(std::string(e.what()).find("no-such-report.xml"), std::string::npos) << e.what();
  }
}

TEST(JunitReport, EmptyFileIsRefused) {
  const fs::path dir = fs::temp_directory_path() / ("qprio-junit-empty-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "empty.xml") << "\n";
  EXPECT_THROW(parse_junit_file(dir / "empty.xml"), ReportError);
  fs::remove_all(dir);
}

TEST(JunitReport, TestcaseWithoutNameIsRefused) {
  EXPECT_THROW(parse_junit_text("<testsuite><testcase classname=\"x\"/></testsuite>", "n.xml"), ReportError);
}

class ReportArguments : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("qprio-report-args-" + std::to_string(::getpid()));
    fs::remove_all(root_);
    for (const char* p : {"a/TEST-one.xml", "a/b/TEST-two.xml", "a/b/c/TEST-three.xml", "a/notes.txt", "x.xml"}) {
      fs::create_directories((root_ / p).parent_path());
      std::ofstream(root_ / p) << "<testsuite/>";
    }
  }
  void TearDown() override { fs::remove_all(root_); }
  std::vector<std::string> names(const std::string& argument) {
    std::vector<std::string> out;
    for (const fs::path& p : expand_report_argument(argument)) out.push_back(fs::relative(p, root_).generic_string());
    return out;
  }
  fs::path root_;
};

TEST_F(ReportArguments, FileDirectoryAndGlobs) {
  EXPECT_EQ(names((root_ / "x.xml").string()), std::vector<std::string>{"x.xml"});
  EXPECT_EQ(names((root_ / "a").string()),
            (std::vector<std::string>{"a/TEST-one.xml", "a/b/TEST-two.xml", "a/b/c/TEST-three.xml"}));
  EXPECT_EQ(names((root_ / "a/*.xml").string()), std::vector<std::string>{"a/TEST-one.xml"});
  EXPECT_EQ(names((root_ / "a/**/TEST-*.xml").string()),
            (std::vector<std::string>{"a/TEST-one.xml", "a/b/TEST-two.xml", "a/b/c/TEST-three.xml"}));
  EXPECT_EQ(names((root_ / "a/b/TEST-t[wx]o.xml").string()), std::vector<std::string>{"a/b/TEST-two.xml"});
}

TEST_F(ReportArguments, NothingMatchedNamesTheArgument) {
  for (const std::string& argument : {(root_ / "nope.xml").string(), (root_ / "a/*.json").string(),
                                      (root_ / "a/b/c/d").string()}) {
    try {
      expand_report_argument(argument);
      FAIL() << argument;
    } catch (const ReportError& e) {
      EXPECT_NE(std::string(e.what()).find(argument), std::string::npos) << e.what();
    }
  }
}

TEST(CycleUpload, FlakyIsOnePassedRunMarkedFlakyAndRerunsBecomeRetries) {
  const std::vector<JunitReport> reports = {parse_junit_file(fixture("TEST-com.example.CalculatorTest.xml"))};
  const CycleUpload upload = build_cycle_upload("42", reports, IdFormat::canonical, {});
  EXPECT_EQ(upload.results, 5u);
  EXPECT_EQ(upload.failures, 2u);
  EXPECT_EQ(upload.skipped, 1u);
  EXPECT_EQ(upload.flaky, 1u);
  EXPECT_EQ(upload.body["cycle"], "42");
  std::map<std::string, std::vector<std::string>> runs;
  for (const auto& r : upload.body["results"]) {
    const std::string test = r["test"].get<std::string>();
    runs[test].push_back(r["verdict"].get<std::string>());
    EXPECT_TRUE(r["duration"].is_number());
    EXPECT_FALSE(r.contains("features"));
    if (test == "com.example.CalculatorTest.loadsRemoteRates") {
      EXPECT_EQ(r["flaky"], true);
      EXPECT_DOUBLE_EQ(r["duration"].get<double>(), 1.502);  // the final, passing run
    } else {
      EXPECT_FALSE(r.contains("flaky")) << test;
    }
  }
  EXPECT_EQ(runs["com.example.CalculatorTest.loadsRemoteRates"], (std::vector<std::string>{"passed"}));
  EXPECT_EQ(runs["com.example.CalculatorTest.dividesByZero"], (std::vector<std::string>{"failed", "failed", "failed"}));
  EXPECT_EQ(runs["com.example.CalculatorTest.parsesLocale(String)[2]"], (std::vector<std::string>{"error", "error"}));
  EXPECT_EQ(runs["com.example.CalculatorTest.addsTwoNumbers"], (std::vector<std::string>{"passed"}));
  EXPECT_EQ(upload.runs_sent, 8u);  // 1 + (1 + 2 reruns) + 1 flaky pass + (1 + 1 rerun) + 1
}

TEST(CycleUpload, RepeatsAcrossReportsAreFlakyWhenTheyDisagree) {
  const JunitReport first = parse_junit_text(
      "<testsuite><testcase classname=\"S\" name=\"a\" time=\"1\"><failure/></testcase>"
      "<testcase classname=\"S\" name=\"b\" time=\"1\"/></testsuite>", "1.xml");
  const JunitReport second = parse_junit_text(
      "<testsuite><testcase classname=\"S\" name=\"a\" time=\"2\"/><testcase classname=\"S\" name=\"b\" time=\"1\"/>"
      "</testsuite>", "2.xml");
  const std::vector<JunitReport> reports = {first, second};
  const CycleUpload upload = build_cycle_upload("c", reports, IdFormat::canonical, {});
  EXPECT_EQ(upload.results, 4u);
  EXPECT_EQ(upload.flaky, 1u);  // S.a failed once, passed once; S.b agreed
  EXPECT_EQ(upload.runs_sent, 4u);
}

}  // namespace
}  // namespace qprio::client

namespace qprio::client {
namespace {

TEST(JunitReport, ReadsTheTestsSourceFileWherePytestGoogleTestAndJestJunitWriteIt) {
  EXPECT_EQ(find_case(parse_junit_file(fixture("pytest-xunit1.xml")), "test_parses_empty").identity.file,
            "tests/unit/test_parser.py");
  EXPECT_EQ(find_case(parse_junit_file(fixture("gtest.xml")), "Adds").identity.file, "t.cpp");
  // jest-junit with addFileAttribute: the absolute path of the test file.
  const JunitReport jest = parse_junit_text(
      "<testsuites name=\"jest tests\"><testsuite name=\"cart\"><testcase classname=\"cart adds\" name=\"cart adds\" "
      "time=\"0.004\" file=\"/builds/shop/src/cart.test.js\"/></testsuite></testsuites>",
      "jest.xml");
  EXPECT_EQ(jest.cases.at(0).identity.file, "/builds/shop/src/cart.test.js");
  EXPECT_EQ(find_case(parse_junit_file(fixture("pytest.xml")), "test_parses_empty").identity.file, "");
}

TEST(CycleUpload, EveryRunOfACaseCarriesItsRepositoryRelativeFile) {
  const JunitReport report = parse_junit_text(
      "<testsuite><testcase classname=\"S\" name=\"a\" file=\"/repo/tests/a_test.cc\"><failure/>"
      "<rerunFailure time=\"1\"/></testcase>"
      "<testcase classname=\"S\" name=\"b\" file=\"/usr/include/elsewhere.h\"/>"
      "<testcase classname=\"S\" name=\"c\"/></testsuite>",
      "gtest.xml");
  const std::vector<JunitReport> reports = {report};
  const CycleUpload upload = build_cycle_upload("c", reports, IdFormat::canonical, {}, [](const std::string& file) {
    return file.starts_with("/repo/") ? file.substr(6) : std::string();
  });
  ASSERT_EQ(upload.body["results"].size(), 4u) << upload.body.dump();
  for (const auto& r : upload.body["results"]) {
    if (r["test"] == "S.a")
      EXPECT_EQ(r["file"], "tests/a_test.cc") << r.dump();  // the first run and its rerun
    else
      EXPECT_FALSE(r.contains("file")) << r.dump();  // outside the checkout, or none reported: not sent
  }
}

TEST(CycleUpload, WithoutANamerTheFileIsSentAsTheReportWroteIt) {
  const std::vector<JunitReport> reports = {parse_junit_file(fixture("pytest-xunit1.xml"))};
  const CycleUpload upload = build_cycle_upload("c", reports, std::nullopt, {});
  ASSERT_FALSE(upload.body["results"].empty());
  for (const auto& r : upload.body["results"]) EXPECT_EQ(r["file"], "tests/unit/test_parser.py") << r.dump();
}

}  // namespace
}  // namespace qprio::client
