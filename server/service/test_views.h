// Test views: what the daemon has recorded about each test of a project (GET .../tests and
// .../tests/{test}), as typed values: the per-test figures read from the stored rolling histories,
// the sort orders a client may ask for, one test's recent results. No transport and no SQL here.
// Pure functions and plain values; thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/tcp/test_history.h"
#include "core/tcp/prioritizer.h"
#include "core/util/enum_names.h"
#include "server/store/test_records.h"

namespace qprio::server {

// How GET .../tests orders its answer. Every order breaks ties by name, so it is total and stable.
enum class TestSort {
  name,          // by name (byte order)
  failure_rate,  // failures / runs, highest first; tests that never ran last
  flaky,         // flaky runs, most first
  duration,      // expected duration, longest first; tests that never ran last
  recent,        // most recently failed first; tests that never failed last
};
inline constexpr auto kTestSortNames = util::make_enum_names<TestSort>({{TestSort::name, "name"},
                                                                         {TestSort::failure_rate, "failure_rate"},
                                                                         {TestSort::flaky, "flaky"},
                                                                         {TestSort::duration, "duration"},
                                                                         {TestSort::recent, "recent"}});

inline constexpr std::size_t kDefaultTestsLimit = 100;
inline constexpr std::size_t kMaxTestsLimit = 1'000'000;
// GET .../tests/{test} answers this many of the test's newest results.
inline constexpr std::size_t kTestResultsShown = 100;

struct TestsQuery {
  TestSort sort = TestSort::name;
  std::size_t limit = kDefaultTestsLimit;
};

// One test's figures; empty optionals are JSON nulls (a value that does not exist yet).
struct TestSummary {
  std::string test;
  std::uint32_t runs = 0;      // cycles in which it ran (skipped results excluded)
  std::uint32_t failures = 0;  // cycles in which it failed or errored
  std::optional<double> failure_rate;  // failures / runs; empty before its first run
  std::uint32_t flaky_runs = 0;        // cycles in which its reruns disagreed
  std::optional<double> flip_rate;     // verdict changes / (runs - 1); empty before its second run
  std::optional<std::uint64_t> last_failure_seq;
  std::optional<std::string> last_failure_cycle;  // the client id; empty when it never failed
  std::optional<std::uint32_t> runs_since_failure;  // runs after the last failure (0: the last run failed)
  std::optional<double> expected_duration;  // seconds, what prioritize assumes; empty before its first run
  std::optional<std::uint64_t> last_seen_seq;
  std::optional<std::string> last_seen_cycle;  // the newest cycle with a result of it (skipped included)
  std::optional<std::string> file;  // its source file as its latest result that named one said; empty: unknown
};

struct TestList {
  std::size_t total = 0;  // tests of the project, before the limit
  std::vector<TestSummary> tests;
};

struct TestDetail {
  TestSummary summary;
  std::vector<store::TestResultRow> results;  // the newest kTestResultsShown, oldest first
};

// The figures of one test from its rolling history, as the project's model holds it. The cycles are
// given as sequence numbers; last_failure_cycle and last_seen_cycle are left empty: they need the
// cycle ids (see cycles_to_name).
TestSummary summarize_test(std::string_view test, const tcp::TestHistory& history);
// The same from a stored row (decodes its history; throws tcp::DecodeError on a corrupt blob); takes
// last_seen_cycle from the row.
TestSummary summarize_test(const store::TestHistoryRow& row);

// Every test the prioritizer has a history of, summarised, sorted by `query.sort` (ties by name) and
// cut to `query.limit`; total counts them all. Reads the in-memory histories only, so its cost is a
// pass over them and a partial sort, whatever the stored history holds.
TestList test_list_of(const tcp::Prioritizer& prioritizer, const TestsQuery& query);

// The sequence numbers of the cycles the summaries name (last failure, last seen), distinct and ascending.
std::vector<std::uint64_t> cycles_to_name(std::span<const TestSummary> tests);
// Fills last_failure_cycle and last_seen_cycle from `seqs` (as cycles_to_name gave them) and their
// client ids; a cycle whose id is missing stays empty.
void name_cycles(std::span<TestSummary> tests, std::span<const std::uint64_t> seqs,
                 std::span<const std::optional<std::string>> ids);

// Sorts by `sort` (ties by name) and keeps the first `limit`.
void sort_and_limit(std::vector<TestSummary>& tests, TestSort sort, std::size_t limit);

// ---- flaky tests (GET .../flaky) ----

inline constexpr std::size_t kDefaultFlakyWindow = 100;
inline constexpr std::size_t kMaxFlakyWindow = 10000;

// A test that both failed and passed on the same code in the window: its reruns disagreed inside a
// cycle, or two cycles of one revision disagreed. A failure alone never makes a test flaky.
struct FlakyTest {
  std::string test;
  std::size_t flaky_runs = 0;  // cycles of the window with evidence (each counted once)
  std::uint64_t runs = 0;      // cycles of the window in which it ran
  double flaky_rate = 0.0;     // flaky_runs / runs
  std::string last_flaky_cycle;
  std::vector<store::FlakyEvidence> evidence;  // oldest first
};

// The stored rows as flaky tests, ordered by rate (highest first), then flaky runs, then name.
std::vector<FlakyTest> flaky_tests_of(std::vector<store::FlakyTestRow> rows);

}  // namespace qprio::server
