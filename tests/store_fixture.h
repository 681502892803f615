// Helpers for the storage tests: synthetic cycles (TempDir comes from tests/support/temp_dir.h).
// Not thread-safe to share a TempDir between tests; the builders are pure functions.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

#include "server/store/records.h"
#include "tests/support/temp_dir.h"

namespace qprio::testing {

// Names are built by appending: "literal" + std::to_string(...) trips GCC 12's false -Wrestrict.
inline std::string numbered(std::string_view prefix, std::uint64_t i) {
  std::string name(prefix);
  name.append(std::to_string(i));
  return name;
}
inline std::string test_name(std::size_t i) { return numbered("suite.Test", i); }

// A cycle of `n` tests where every `fail_every`-th test fails (0: none), its features and model
// carrying recognisable bytes so round trips can be checked exactly.
inline store::NewCycle make_cycle(const std::string& project, const std::string& cycle_id, std::size_t n,
                                  std::uint64_t model_version, std::size_t fail_every = 3) {
  store::NewCycle c;
  c.project = project;
  c.cycle_id = cycle_id;
  c.content_hash = "hash-" + cycle_id;
  c.tests = static_cast<std::uint32_t>(n);
  for (std::size_t i = 0; i < n; ++i) {
    store::ResultRecord r;
    r.test = test_name(i);
    const bool failed = fail_every != 0 && i % fail_every == 0;
    r.verdict = failed ? tcp::Verdict::failed : tcp::Verdict::passed;
    r.duration = 0.5 + static_cast<double>(i) * 0.01;
    r.flaky = (i % 7 == 0);
    r.runs = r.flaky ? 2 : 1;
    if (failed) ++c.failures;
    c.results.push_back(r);

    store::TestHistoryRecord f;
    f.test = r.test;
    f.history = store::Blob(16, static_cast<std::uint8_t>((i + model_version) & 0xff));
    f.runs = model_version;
    f.last_verdict = r.verdict;
    f.expected_duration = r.duration;
    c.histories.push_back(std::move(f));
  }
  c.model.version = model_version;
  c.model.model_blob = store::Blob(256, static_cast<std::uint8_t>(model_version & 0xff));
  c.model.hyperparameters = R"({"alpha":0.5,"gamma":0.9,"epsilon":0.1})";
  c.model.cycles_seen = model_version;
  if (c.failures > 0) {
    c.evaluation.apfd = 0.75;
    c.evaluation.apfdc = 0.7;
  }
  c.evaluation.nrpa = 0.9;
  c.evaluation.source = store::EvaluationSource::model;
  return c;
}

}  // namespace qprio::testing
