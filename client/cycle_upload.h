// CycleUpload: the body `qprio record` posts for one CI cycle, built from parsed JUnit reports,
// and the counts its summary line prints. Pure function of its inputs; safe from any thread.
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "client/junit_report.h"
#include "client/test_id.h"

namespace qprio::client {

struct CycleUpload {
  nlohmann::json body;         // {"cycle": ..., "results": [{"test","verdict","duration"[,"flaky"][,"file"]}...]}
  std::size_t results = 0;     // test cases read from the reports
  std::size_t failures = 0;    // of them failed or errored
  std::size_t skipped = 0;
  std::size_t flaky = 0;       // distinct tests marked flaky (Surefire) or whose repeated runs disagreed
  std::size_t runs_sent = 0;   // entries in body["results"]
  // Each test once, in the order its first test case appears in the reports (given order, then each
  // report's order): the order the tests ran for pytest, GoogleTest, ctest and jest-junit, sent as
  // "executed_order" so qpriod scores what ran, not what it served.
  std::vector<std::string> executed_order;
};

// A Surefire flaky test (flakyFailure/flakyError: failed, then passed on rerun) is sent as one run,
// passed with "flaky": true and the duration of the final, passing run: the test passed, and its
// duration stays the cost of one run, comparable with every other test's. A failing rerun
// (rerunFailure/rerunError) is sent as one more failed run: qpriod merges runs of one name as
// retries (failed if any run failed, durations add).
// `format` nullopt (record's default, --id-format auto): pytest node ids for a report pytest wrote,
// canonical ids for every other report (see default_id_format).
// A test case's `file` attribute (pytest, GoogleTest, jest-junit write one) becomes each of its runs'
// "file", the repository-relative path `source_file` makes of it (empty: not sent); without
// `source_file` as the report wrote it.
using SourceFileNamer = std::function<std::string(const std::string& reported)>;
CycleUpload build_cycle_upload(const std::string& cycle, std::span<const JunitReport> reports,
                               std::optional<IdFormat> format, const FileExists& exists,
                               const SourceFileNamer& source_file = {});

IdFormat default_id_format(const JunitReport& report) noexcept;

}  // namespace qprio::client
