// JUnit XML reports: the test cases that pytest, GoogleTest, ctest, Maven Surefire, jest-junit and
// go-junit-report write, read safely (no DTD, no entities) into plain values. Stateless; thread-safe.
#pragma once

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "client/test_id.h"
#include "core/tcp/result.h"

namespace qprio::client {

// A report that cannot be used; the message always names the file.
class ReportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A directory (or glob) whose reports could not all be listed: posting the rest would record a
// partial cycle, so `record` sends nothing.
class ReportWalkError : public ReportError {
 public:
  using ReportError::ReportError;
};

struct JunitCase {
  CaseIdentity identity;
  tcp::Verdict verdict = tcp::Verdict::passed;
  double duration = 0.0;  // seconds of the final run; 0 when absent or unparsable (unparsable: a warning)
  // Maven Surefire reruns. flaky: failed `flaky_failed_runs` times, then passed (flakyFailure/Error);
  // rerun_failed_runs: extra failing reruns of a failed test (rerunFailure/Error).
  bool flaky = false;
  std::vector<double> flaky_failed_runs;  // durations of the failed attempts before the pass
  std::vector<double> rerun_failed_runs;  // durations of the failing reruns
};

struct JunitReport {
  std::string source;  // the file name (or label) used in messages
  std::vector<JunitCase> cases;
  bool written_by_pytest = false;  // a <testsuite name="pytest">: `record` then uses pytest node ids by default
  // What was read with a loss (a time attribute that is not a number), each naming the file and test.
  std::vector<std::string> warnings;
};

// A JUnit `time` attribute in seconds: "0.012", "1e-3", "3,000.5" (comma groups), "1,5" and
// "1.234,5" (decimal comma). Empty for anything else (text, negative, inf/nan, "1,2,3").
std::optional<double> parse_junit_seconds(std::string_view text);

// Throws ReportError naming `source` for malformed XML, a DOCTYPE, or a root that is neither
// <testsuites> nor <testsuite>.
JunitReport parse_junit_text(std::string_view xml, const std::string& source);
JunitReport parse_junit_file(const std::filesystem::path& path);

// REPORT arguments: a file, a directory (every *.xml below it, recursively), or a glob
// (*, ?, [...], and ** for any number of directories). Sorted, without duplicates.
// Throws ReportError naming the argument when it matches nothing, and when a directory below it
// cannot be read (a partial list would post a partial cycle).
std::vector<std::filesystem::path> expand_report_argument(const std::string& argument);

}  // namespace qprio::client
