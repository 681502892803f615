// The per-test views without transport: the routes of .../tests and .../tests/{test} (ids with '/'),
// the figures summarize_test reads from a stored history, sort orders with their tie rules, the limit,
// the query parameters' refusals, and the naming of failure cycles.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/tcp/byte_codec.h"
#include "core/tcp/test_history.h"
#include "core/tcp/prioritizer.h"
#include "server/http/api_error.h"
#include "server/http/router.h"
#include "server/service/test_views.h"
#include "server/http/test_views_http.h"

namespace qprio::server {
namespace {

tcp::MergedResult run(const std::string& test, tcp::Verdict verdict, double duration, bool flaky = false) {
  tcp::MergedResult m;
  m.test = test;
  m.verdict = verdict;
  m.duration = duration;
  m.flaky = flaky;
  return m;
}

store::TestHistoryRow row_of(const std::string& name, const tcp::TestHistory& h) {
  store::TestHistoryRow row;
  row.test = name;
  row.history = h.to_bytes();
  return row;
}

TestSummary summary(const std::string& name, std::uint32_t runs, std::optional<double> rate,
                    std::uint32_t flaky_runs, std::optional<double> duration, std::optional<std::uint64_t> failed_at) {
  TestSummary s;
  s.test = name;
  s.runs = runs;
  s.failure_rate = rate;
  s.flaky_runs = flaky_runs;
  s.expected_duration = duration;
  s.last_failure_seq = failed_at;
  return s;
}

std::vector<std::string> names(const std::vector<TestSummary>& tests) {
  std::vector<std::string> out;
  for (const auto& t : tests) out.push_back(t.test);
  return out;
}

TEST(TestViewRoutes, ListAndOneTestWithSlashesInItsId) {
  const auto list = match_route("/api/v1/projects/web/tests");
  ASSERT_TRUE(list);
  EXPECT_EQ(list->id, RouteId::tests);
  EXPECT_EQ(list->label, "/api/v1/projects/{project}/tests");
  EXPECT_EQ(list->project, "web");
  EXPECT_EQ(list->allow_header(), "GET, HEAD");
  EXPECT_TRUE(route_names_project(RouteId::tests));

  const auto one = match_route("/api/v1/projects/web/tests/pkg/test_a.py::test_b");
  ASSERT_TRUE(one);
  EXPECT_EQ(one->id, RouteId::test);
  EXPECT_EQ(one->label, "/api/v1/projects/{project}/tests/{test}");
  EXPECT_EQ(one->project, "web");
  EXPECT_EQ(one->test, "pkg/test_a.py::test_b");
  EXPECT_TRUE(one->cycle.empty());
  EXPECT_FALSE(one->allows("POST"));
  EXPECT_TRUE(route_names_project(RouteId::test));

  EXPECT_FALSE(match_route("/api/v1/projects/web/tests/"));
  EXPECT_FALSE(match_route("/api/v1/projects//tests"));
}

TEST(TestViewSummary, FiguresOfAStoredHistory) {
  tcp::TestHistory h;
  h.observe(run("t", tcp::Verdict::passed, 1.0), 0);
  h.observe(run("t", tcp::Verdict::failed, 3.0), 1);
  h.observe(run("t", tcp::Verdict::skipped, 0.0), 2);
  h.observe(run("t", tcp::Verdict::passed, 2.0, true), 3);
  const TestSummary s = summarize_test(row_of("t", h));
  EXPECT_EQ(s.runs, 3u);
  EXPECT_EQ(s.failures, 1u);
  EXPECT_DOUBLE_EQ(*s.failure_rate, 1.0 / 3.0);
  EXPECT_EQ(s.flaky_runs, 1u);
  EXPECT_DOUBLE_EQ(*s.flip_rate, 1.0);  // two flips over two chances
  EXPECT_EQ(s.last_failure_seq, 2u);    // cycle index 1 is the project's second cycle
  EXPECT_EQ(s.runs_since_failure, 1u);
  EXPECT_DOUBLE_EQ(*s.expected_duration, 2.0);  // median of 1, 3, 2
}

TEST(TestViewSummary, NothingExistsBeforeTheFirstRun) {
  tcp::TestHistory h;
  h.observe(run("t", tcp::Verdict::skipped, 0.0), 0);
  const TestSummary s = summarize_test(row_of("t", h));
  EXPECT_EQ(s.runs, 0u);
  EXPECT_FALSE(s.failure_rate);
  EXPECT_FALSE(s.flip_rate);
  EXPECT_FALSE(s.expected_duration);
  EXPECT_FALSE(s.last_failure_seq);
  EXPECT_FALSE(s.runs_since_failure);
  store::TestHistoryRow without;
  without.test = "bare";
  EXPECT_EQ(summarize_test(without).runs, 0u);
}

TEST(TestViewSummary, ACorruptHistoryIsADecodeErrorNotAFigure) {
  store::TestHistoryRow row;
  row.test = "t";
  row.history = store::Blob{1, 2, 3};
  EXPECT_THROW(summarize_test(row), tcp::DecodeError);
}

TEST(TestViewSort, EachOrderBreaksTiesByNameAndPutsMissingValuesLast) {
  const std::vector<TestSummary> tests = {
      summary("d", 4, 0.5, 0, 1.0, 3), summary("a", 0, std::nullopt, 0, std::nullopt, std::nullopt),
      summary("c", 2, 0.5, 2, 5.0, 1), summary("b", 8, 0.0, 2, 1.0, std::nullopt)};
  using V = std::vector<std::string>;
  auto sorted = [&](TestSort sort, std::size_t limit = 100) {
    auto copy = tests;
    sort_and_limit(copy, sort, limit);
    return names(copy);
  };
  EXPECT_EQ(sorted(TestSort::name), (V{"a", "b", "c", "d"}));
  EXPECT_EQ(sorted(TestSort::failure_rate), (V{"c", "d", "b", "a"}));
  EXPECT_EQ(sorted(TestSort::flaky), (V{"c", "b", "a", "d"}));  // same flaky runs: fewer runs first
  EXPECT_EQ(sorted(TestSort::duration), (V{"c", "b", "d", "a"}));
  EXPECT_EQ(sorted(TestSort::recent), (V{"d", "c", "a", "b"}));
  EXPECT_EQ(sorted(TestSort::duration, 2), (V{"c", "b"}));
  EXPECT_EQ(sorted(TestSort::name, 0), V{});
}

TEST(TestViewSort, CyclesAreLookedUpOncePerDistinctCycle) {
  std::vector<TestSummary> tests = {summary("a", 1, 1.0, 0, 1.0, 7), summary("b", 1, 1.0, 0, 1.0, 3),
                                    summary("c", 1, 1.0, 0, 1.0, 7), summary("d", 1, 0.0, 0, 1.0, std::nullopt),
                                    summary("e", 1, 1.0, 0, 1.0, 9)};
  tests[0].last_seen_seq = 9;
  tests[3].last_seen_seq = 8;
  tests[4].last_seen_seq = 8;
  tests[4].last_seen_cycle = "eight";  // already named (from the stored row): not looked up again
  const auto seqs = cycles_to_name(tests);
  EXPECT_EQ(seqs, (std::vector<std::uint64_t>{3, 7, 8, 9}));
  const std::vector<std::optional<std::string>> ids = {"three", "seven", "eight", std::nullopt};
  name_cycles(tests, seqs, ids);
  EXPECT_EQ(tests[0].last_failure_cycle, "seven");
  EXPECT_FALSE(tests[0].last_seen_cycle);  // a cycle no longer stored names nothing
  EXPECT_EQ(tests[1].last_failure_cycle, "three");
  EXPECT_EQ(tests[2].last_failure_cycle, "seven");
  EXPECT_FALSE(tests[3].last_failure_cycle);
  EXPECT_EQ(tests[3].last_seen_cycle, "eight");
  EXPECT_FALSE(tests[4].last_failure_cycle);
  EXPECT_EQ(tests[4].last_seen_cycle, "eight");
}

TEST(TestViewList, TheModelsHistoriesGiveTheStoredFigures) {
  tcp::Prioritizer p;
  p.learn(std::vector<tcp::MergedResult>{run("a", tcp::Verdict::failed, 2.0), run("b", tcp::Verdict::passed, 1.0),
                                         run("s", tcp::Verdict::skipped, 0.0)});
  p.learn(std::vector<tcp::MergedResult>{run("a", tcp::Verdict::passed, 4.0), run("b", tcp::Verdict::failed, 1.0)});
  const TestList list = test_list_of(p, TestsQuery{TestSort::recent, 2});
  EXPECT_EQ(list.total, 3u);
  ASSERT_EQ(names(list.tests), (std::vector<std::string>{"b", "a"}));
  EXPECT_EQ(list.tests[0].last_failure_seq, 2u);
  EXPECT_EQ(list.tests[0].last_seen_seq, 2u);
  EXPECT_EQ(list.tests[1].last_failure_seq, 1u);
  EXPECT_EQ(list.tests[1].runs_since_failure, 1u);
  EXPECT_DOUBLE_EQ(*list.tests[1].expected_duration, 3.0);
  const TestList all = test_list_of(p, TestsQuery{TestSort::name, 10});
  ASSERT_EQ(names(all.tests), (std::vector<std::string>{"a", "b", "s"}));
  EXPECT_EQ(all.tests[2].runs, 0u);
  EXPECT_EQ(all.tests[2].last_seen_seq, 1u);  // skipped only: seen, never run
  // The same figures as the stored row of the same history.
  for (const TestSummary& t : all.tests) {
    store::TestHistoryRow row = row_of(t.test, *p.history(t.test));
    row.last_seen_seq = *t.last_seen_seq;
    const TestSummary stored = summarize_test(row);
    EXPECT_EQ(stored.runs, t.runs);
    EXPECT_EQ(stored.failures, t.failures);
    EXPECT_EQ(stored.failure_rate, t.failure_rate);
    EXPECT_EQ(stored.last_failure_seq, t.last_failure_seq);
    EXPECT_EQ(stored.last_seen_seq, t.last_seen_seq);
    EXPECT_EQ(stored.expected_duration, t.expected_duration);
  }
}

TEST(TestViewQuery, DefaultsAndRefusalsNameTheParameter) {
  const TestsQuery none = parse_tests_query({});
  EXPECT_EQ(none.sort, TestSort::name);
  EXPECT_EQ(none.limit, kDefaultTestsLimit);
  const TestsQuery q = parse_tests_query({{"sort", "recent"}, {"limit", "7"}});
  EXPECT_EQ(q.sort, TestSort::recent);
  EXPECT_EQ(q.limit, 7u);
  auto refusal = [](httplib::Params params) -> std::string {
    try {
      parse_tests_query(params);
    } catch (const ApiError& e) {
      EXPECT_EQ(e.status(), 400);
      return e.what();
    }
    return "accepted";
  };
  EXPECT_NE(refusal({{"sort", "size"}}).find("sort"), std::string::npos);
  for (const char* limit : {"0", "-1", "x", "1000001", " 5"}) {
    EXPECT_NE(refusal({{"limit", limit}}).find("limit"), std::string::npos) << limit;
  }
  EXPECT_NE(refusal({{"sort", "name"}, {"sort", "flaky"}}).find("sort"), std::string::npos);
}

}  // namespace
}  // namespace qprio::server
