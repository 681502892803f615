// CycleUpload: the body `qprio record` posts for one CI cycle, built from parsed JUnit reports,
// and the counts its summary line prints. Pure function of its inputs; safe from any thread.
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <span>
#include <string>

#include "client/junit_report.h"
#include "client/test_id.h"

namespace qprio::client {

struct CycleUpload {
  nlohmann::json body;         // {"cycle": ..., "results": [{"test","verdict","duration"}...]}
  std::size_t results = 0;     // test cases read from the reports
  std::size_t failures = 0;    // of them failed or errored
  std::size_t skipped = 0;
  std::size_t flaky = 0;       // distinct tests whose runs disagreed (Surefire flaky, or repeats)
  std::size_t runs_sent = 0;   // entries in body["results"]
};

// A Surefire flaky test (failed, then passed on rerun) is sent as one failed run per failed attempt
// followed by its passing run, and a failing rerun as one more failed run: qpriod merges runs of
// one name as retries (failed if any run failed, durations add, flaky when they disagree), so the
// flake reaches the history features through the only channel the API has.
CycleUpload build_cycle_upload(const std::string& cycle, std::span<const JunitReport> reports, IdFormat format,
                               const FileExists& exists);

}  // namespace qprio::client
