// The typed rows behind the per-test views (GET .../tests, .../tests/{test}): each test's stored rolling
// history with the cycles it names, and one test's recent results. Free of SQL; plain values, no shared state.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/tcp/result.h"
#include "server/store/records.h"

namespace qprio::store {

// One test of a project as the store holds it: its serialized tcp::TestHistory (opaque here) and the
// cycle it was last seen in (with a result of any verdict, skipped included).
struct TestHistoryRow {
  std::string test;
  std::optional<Blob> history;      // empty for a test recorded without a history (none today)
  double expected_duration = 0.0;   // seconds, as stored beside the history
  std::uint64_t last_seen_seq = 0;  // 0 when it never had a result
  std::optional<std::string> last_seen_cycle;  // the client id of that cycle; empty when it is gone
};

// One stored result of one test, with the cycle it belongs to.
struct TestResultRow {
  std::string cycle;  // the client's cycle id
  std::uint64_t seq = 0;
  tcp::Verdict verdict = tcp::Verdict::passed;
  double duration = 0.0;
  bool flaky = false;
  std::uint32_t runs = 1;
};

// One test with its newest results, oldest first.
struct TestResults {
  TestHistoryRow test;
  std::vector<TestResultRow> results;
};

// One reason to call a test flaky, found in cycle `cycle`: its reruns disagreed inside the cycle
// (`revision` empty), or it disagreed with `other_cycle`, an earlier cycle of the same `revision`.
struct FlakyEvidence {
  std::string cycle;
  std::uint64_t seq = 0;
  std::optional<std::string> revision;
  std::optional<std::string> other_cycle;
};

// A test with flaky evidence in a window of the newest cycles.
struct FlakyTestRow {
  std::string test;
  std::uint64_t runs = 0;  // results in the window that ran (skipped excluded)
  std::vector<FlakyEvidence> evidence;  // oldest first
};

}  // namespace qprio::store
