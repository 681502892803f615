#include "server/service/test_views.h"

#include <algorithm>

#include "core/tcp/test_history.h"

namespace qprio::server {

namespace {

// Descending on an optional key, empty ones last.
template <typename T>
int compare_desc(const std::optional<T>& a, const std::optional<T>& b) {
  if (a.has_value() != b.has_value()) return a.has_value() ? -1 : 1;
  if (!a) return 0;
  if (*a != *b) return *a > *b ? -1 : 1;
  return 0;
}

template <typename T>
int compare_desc(const T& a, const T& b) {
  if (a != b) return a > b ? -1 : 1;
  return 0;
}

// <0 when `a` comes first under `sort`, before the tie on names.
int compare(const TestSummary& a, const TestSummary& b, TestSort sort) {
  switch (sort) {
    case TestSort::name:
      return 0;
    case TestSort::failure_rate:
      if (int c = compare_desc(a.failure_rate, b.failure_rate)) return c;
      return compare_desc(a.failures, b.failures);
    case TestSort::flaky:
      if (int c = compare_desc(a.flaky_runs, b.flaky_runs)) return c;
      return compare_desc(a.runs, b.runs) * -1;  // the same flaky count over fewer runs is the flakier
    case TestSort::duration:
      return compare_desc(a.expected_duration, b.expected_duration);
    case TestSort::recent:
      return compare_desc(a.last_failure_seq, b.last_failure_seq);
  }
  return 0;
}

}  // namespace

TestSummary summarize_test(std::string_view test, const tcp::TestHistory& h) {
  TestSummary s;
  s.test = std::string(test);
  s.runs = h.runs;
  s.failures = h.failures;
  s.flaky_runs = h.flaky_runs;
  if (h.runs > 0) {
    s.failure_rate = static_cast<double>(h.failures) / h.runs;
    // What prioritize assumes for the test (Prioritizer::expected_duration of a known test).
    s.expected_duration = h.median_recent_duration();
  }
  if (h.runs > 1) s.flip_rate = h.flip_rate();
  // A history's cycle index counts the cycles the project's model learned, from 0; cycles are learned
  // exactly once, in commit order, so index i is the cycle of sequence number i + 1.
  if (h.last_failure_cycle) s.last_failure_seq = *h.last_failure_cycle + 1;
  if (h.last_result_cycle) s.last_seen_seq = *h.last_result_cycle + 1;
  if (auto since = h.runs_since_failure()) s.runs_since_failure = *since - 1;
  if (!h.file.empty()) s.file = h.file;
  return s;
}

TestSummary summarize_test(const store::TestHistoryRow& row) {
  TestSummary s;
  if (row.history) {
    s = summarize_test(row.test, tcp::TestHistory::from_bytes(*row.history));
  } else {
    s.test = row.test;
  }
  s.last_seen_seq = row.last_seen_seq > 0 ? std::optional<std::uint64_t>(row.last_seen_seq) : std::nullopt;
  s.last_seen_cycle = row.last_seen_cycle;
  return s;
}

TestList test_list_of(const tcp::Prioritizer& prioritizer, const TestsQuery& query) {
  TestList list;
  list.total = prioritizer.histories();
  list.tests.reserve(list.total);
  prioritizer.for_each_history(
      [&](std::string_view test, const tcp::TestHistory& h) { list.tests.push_back(summarize_test(test, h)); });
  sort_and_limit(list.tests, query.sort, query.limit);
  return list;
}

std::vector<std::uint64_t> cycles_to_name(std::span<const TestSummary> tests) {
  std::vector<std::uint64_t> seqs;
  for (const auto& t : tests) {
    if (t.last_failure_seq) seqs.push_back(*t.last_failure_seq);
    if (t.last_seen_seq && !t.last_seen_cycle) seqs.push_back(*t.last_seen_seq);
  }
  std::sort(seqs.begin(), seqs.end());
  seqs.erase(std::unique(seqs.begin(), seqs.end()), seqs.end());
  return seqs;
}

void name_cycles(std::span<TestSummary> tests, std::span<const std::uint64_t> seqs,
                 std::span<const std::optional<std::string>> ids) {
  const auto id_of = [&](std::uint64_t seq) -> std::optional<std::string> {
    const auto it = std::lower_bound(seqs.begin(), seqs.end(), seq);
    if (it == seqs.end() || *it != seq) return std::nullopt;
    const auto i = static_cast<std::size_t>(it - seqs.begin());
    return i < ids.size() ? ids[i] : std::nullopt;
  };
  for (auto& t : tests) {
    if (t.last_failure_seq) t.last_failure_cycle = id_of(*t.last_failure_seq);
    if (t.last_seen_seq && !t.last_seen_cycle) t.last_seen_cycle = id_of(*t.last_seen_seq);
  }
}

void sort_and_limit(std::vector<TestSummary>& tests, TestSort sort, std::size_t limit) {
  const auto less = [sort](const TestSummary& a, const TestSummary& b) {
    if (int c = compare(a, b, sort)) return c < 0;
    return a.test < b.test;
  };
  const std::size_t n = std::min(limit, tests.size());
  std::partial_sort(tests.begin(), tests.begin() + static_cast<std::ptrdiff_t>(n), tests.end(), less);
  tests.resize(n);
}

std::vector<FlakyTest> flaky_tests_of(std::vector<store::FlakyTestRow> rows) {
  std::vector<FlakyTest> out;
  out.reserve(rows.size());
  for (auto& row : rows) {
    if (row.evidence.empty()) continue;
    FlakyTest t;
    t.test = std::move(row.test);
    std::vector<std::uint64_t> seqs;
    for (const auto& e : row.evidence) seqs.push_back(e.seq);
    seqs.erase(std::unique(seqs.begin(), seqs.end()), seqs.end());  // evidence is oldest first
    t.flaky_runs = seqs.size();
    // Evidence is a run of the test, so runs >= flaky_runs; max() guards a skipped-then-rerun oddity.
    t.runs = std::max<std::uint64_t>(row.runs, t.flaky_runs);
    t.flaky_rate = static_cast<double>(t.flaky_runs) / static_cast<double>(t.runs);
    t.last_flaky_cycle = row.evidence.back().cycle;
    t.evidence = std::move(row.evidence);
    out.push_back(std::move(t));
  }
  std::sort(out.begin(), out.end(), [](const FlakyTest& a, const FlakyTest& b) {
    if (a.flaky_rate != b.flaky_rate) return a.flaky_rate > b.flaky_rate;
    if (a.flaky_runs != b.flaky_runs) return a.flaky_runs > b.flaky_runs;
    return a.test < b.test;
  });
  return out;
}

}  // namespace qprio::server
