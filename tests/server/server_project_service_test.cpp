// ProjectService in-process over a real SQLite store: ingest, idempotent retry, conflict, ranking, reads, delete.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "server/service/model_mapping.h"
#include "server/service/project_service.h"
#include "server/service/service_error.h"
#include "server/store/store.h"
#include "server/store/store_error.h"
#include "server/service/validation.h"
#include "core/tcp/pairwise_agent.h"
#include "tests/support/rate_history.h"
#include "tests/support/server_fixture.h"

namespace qprio::server {
namespace {

using qprio::testing::cycle_name;
using qprio::testing::cycle_request;
using qprio::testing::result;
using qprio::testing::ServerStack;
using qprio::testing::uniform_cycle;
using tcp::Verdict;

using qprio::testing::service_error_of;

class ProjectServiceTest : public ::testing::Test {
 protected:
  ServerStack stack;
  ProjectService& service = *stack.service;
  store::Store& store = *stack.store;
};

TEST_F(ProjectServiceTest, IngestCreatesTheCycleWithCountsVersionOneAndModelEvaluation) {
  const auto r = service.ingest_cycle("alpha", uniform_cycle("c1", 4, {"t1", "t3"}));
  EXPECT_TRUE(r.created);
  EXPECT_EQ(r.cycle.project, "alpha");
  EXPECT_EQ(r.cycle.client_id, "c1");
  EXPECT_EQ(r.cycle.tests, 4u);
  EXPECT_EQ(r.cycle.failures, 2u);
  EXPECT_EQ(r.cycle.model_version, 1u);
  EXPECT_EQ(r.cycle.seq, 1u);
  ASSERT_TRUE(r.cycle.evaluation.has_value());
  EXPECT_EQ(r.cycle.evaluation->source, store::EvaluationSource::model);
  EXPECT_TRUE(r.cycle.evaluation->apfd.has_value());
  EXPECT_EQ(r.learned.ranked_tests, 4u);
  EXPECT_EQ(r.learned.failures, 2u);
  EXPECT_TRUE(store.project_exists("alpha"));
}

TEST_F(ProjectServiceTest, RetryWithSameContentIsNotCreatedAndAnswersTheStoredCycle) {
  const auto request = uniform_cycle("c1", 3, {"t0"});
  const auto first = service.ingest_cycle("alpha", request);
  const auto retry = service.ingest_cycle("alpha", request);
  EXPECT_FALSE(retry.created);
  EXPECT_EQ(retry.cycle.seq, first.cycle.seq);
  EXPECT_EQ(retry.cycle.content_hash, first.cycle.content_hash);
  EXPECT_EQ(retry.cycle.tests, first.cycle.tests);
  EXPECT_EQ(retry.cycle.failures, first.cycle.failures);
  EXPECT_EQ(retry.cycle.model_version, 1u);
  EXPECT_EQ(retry.cycle.created_at_ms, first.cycle.created_at_ms);
  ASSERT_TRUE(retry.cycle.evaluation.has_value());
  EXPECT_EQ(retry.cycle.evaluation->apfd, first.cycle.evaluation->apfd);
  // The retry trained nothing: the model stays at version 1, one cycle recorded.
  const auto summary = service.summary("alpha");
  EXPECT_EQ(summary.counts.cycles, 1u);
  EXPECT_EQ(summary.counts.model_version, 1u);
  EXPECT_EQ(stack.cache->get("alpha")->version, 1u);
}

TEST_F(ProjectServiceTest, RetryWithDifferentContentIsAConflictAndWritesNothing) {
  service.ingest_cycle("alpha", uniform_cycle("c1", 3, {"t0"}));
  const auto before = service.cycle("alpha", "c1");
  const auto e = service_error_of([&] { service.ingest_cycle("alpha", uniform_cycle("c1", 3, {"t1"})); });
  EXPECT_EQ(e.status(), 409);
  EXPECT_EQ(e.code(), "cycle_conflict");
  const auto after = service.cycle("alpha", "c1");
  ASSERT_EQ(after.results.size(), before.results.size());
  for (std::size_t i = 0; i < after.results.size(); ++i) {
    EXPECT_EQ(after.results[i].test, before.results[i].test);
    EXPECT_EQ(after.results[i].verdict, before.results[i].verdict);
  }
  EXPECT_EQ(after.cycle.content_hash, before.cycle.content_hash);
  const auto summary = service.summary("alpha");
  EXPECT_EQ(summary.counts.cycles, 1u);
  EXPECT_EQ(summary.counts.model_version, 1u);
  EXPECT_EQ(stack.cache->get("alpha")->version, 1u);
  // The next new cycle still trains as version 2.
  EXPECT_EQ(service.ingest_cycle("alpha", uniform_cycle("c2", 3, {"t0"})).cycle.model_version, 2u);
}

TEST_F(ProjectServiceTest, AStaleCacheIsRefusedAsAConflictWritesNothingAndTheRetryTrainsOnTheCommittedModel) {
  // A second service with its own cache over the same database (a second daemon, or one restarted).
  StoreModelRepository other_repository(store);
  ModelCache other_cache(other_repository);
  ProjectService other(store, other_cache);
  service.ingest_cycle("alpha", uniform_cycle("c1", 3, {"t0"}));
  EXPECT_EQ(other.ingest_cycle("alpha", uniform_cycle("c2", 3, {"t0"})).cycle.model_version, 2u);
  // This service still caches version 1: its commit must not overwrite version 2.
  try {
    service.ingest_cycle("alpha", uniform_cycle("c3", 3, {"t1"}));
    ADD_FAILURE() << "a model trained from a stale version was committed";
  } catch (const store::StoreError& e) {
    EXPECT_EQ(e.kind(), store::StoreErrorKind::stale_version);
  }
  EXPECT_EQ(service.summary("alpha").counts.cycles, 2u);
  EXPECT_FALSE(store.cycle_results("alpha", "c3").has_value());
  const auto retry = service.ingest_cycle("alpha", uniform_cycle("c3", 3, {"t1"}));
  EXPECT_TRUE(retry.created);
  EXPECT_EQ(retry.cycle.model_version, 3u);
  EXPECT_EQ(stack.cache->get("alpha")->version, 3u);
}

TEST_F(ProjectServiceTest, FlakyMarkAloneMakesARetryAConflict) {
  auto request = uniform_cycle("c1", 2, {});
  service.ingest_cycle("alpha", request);
  request.results[0].flaky = true;
  EXPECT_EQ(service_error_of([&] { service.ingest_cycle("alpha", request); }).code(), "cycle_conflict");
}

TEST_F(ProjectServiceTest, TestsThatKeepFailingRankAheadOfTestsThatKeepPassing) {
  const std::vector<std::string> failing = {"t2", "t5"};
  for (std::size_t i = 0; i < 4; ++i) service.ingest_cycle("alpha", uniform_cycle(cycle_name(i), 8, failing));
  PrioritizeRequest request;
  for (std::size_t i = 0; i < 8; ++i) request.tests.push_back("t" + std::to_string(i));
  const auto ranked = service.rank("alpha", request);
  EXPECT_EQ(ranked.model_version, 4u);
  EXPECT_EQ(ranked.unknown_tests, 0u);
  ASSERT_EQ(ranked.order.size(), 8u);
  std::vector<std::string> sorted = ranked.order.strings();
  std::sort(sorted.begin(), sorted.end());
  std::vector<std::string> expected = request.tests.strings();
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(sorted, expected);  // a permutation of what was asked
  std::vector<std::string> head(ranked.order.begin(), ranked.order.begin() + 2);
  std::sort(head.begin(), head.end());
  EXPECT_EQ(head, failing);
  EXPECT_FALSE(ranked.selected.has_value());
  EXPECT_FALSE(ranked.cycle.has_value());
}

TEST_F(ProjectServiceTest, RankCountsTestsWithoutHistoryAsUnknown) {
  service.ingest_cycle("alpha", uniform_cycle("c1", 3, {}));
  PrioritizeRequest request;
  request.tests = {"t0", "brand.new", "t1", "other.new"};
  const auto ranked = service.rank("alpha", request);
  EXPECT_EQ(ranked.unknown_tests, 2u);
  EXPECT_EQ(ranked.order.size(), 4u);
}

TEST_F(ProjectServiceTest, RankOfAnUnknownProjectGivesTheColdOrderAndCreatesNothing) {
  PrioritizeRequest request;
  request.tests = {"a", "b", "c"};
  const auto ranked = service.rank("nobody", request);
  EXPECT_EQ(ranked.model_version, 0u);
  EXPECT_EQ(ranked.unknown_tests, 3u);
  EXPECT_EQ(ranked.order.size(), 3u);
  EXPECT_FALSE(store.project_exists("nobody"));
  EXPECT_EQ(stack.cache->size(), 0u);
}

TEST_F(ProjectServiceTest, RankWithACycleIdSavesTheServedOrderAndTheIngestIsScoredAsServed) {
  service.ingest_cycle("alpha", uniform_cycle("c1", 4, {"t3"}));
  PrioritizeRequest request;
  request.tests = {"t0", "t1", "t2", "t3"};
  request.cycle = "c2";
  const auto ranked = service.rank("alpha", request);
  ASSERT_TRUE(ranked.cycle.has_value());
  EXPECT_EQ(*ranked.cycle, "c2");
  const auto served = store.find_served_order("alpha", "c2");
  ASSERT_TRUE(served.has_value());
  EXPECT_EQ(served->order, ranked.order);
  EXPECT_EQ(served->model_version, 1u);

  const auto r = service.ingest_cycle("alpha", uniform_cycle("c2", 4, {"t3"}));
  ASSERT_TRUE(r.cycle.evaluation.has_value());
  EXPECT_EQ(r.cycle.evaluation->source, store::EvaluationSource::served);
  // A cycle id nobody asked an order for is scored with the model's own order.
  const auto r3 = service.ingest_cycle("alpha", uniform_cycle("c3", 4, {"t3"}));
  EXPECT_EQ(r3.cycle.evaluation->source, store::EvaluationSource::model);
}

TEST_F(ProjectServiceTest, RankWithACycleIdCreatesAnUnknownProject) {
  PrioritizeRequest request;
  request.tests = {"a", "b"};
  request.cycle = "c1";
  service.rank("fresh", request);
  EXPECT_TRUE(store.project_exists("fresh"));
  const auto r = service.ingest_cycle("fresh", cycle_request("c1", {result("a", Verdict::failed), result("b", Verdict::passed)}));
  EXPECT_EQ(r.cycle.evaluation->source, store::EvaluationSource::served);
  EXPECT_EQ(r.cycle.model_version, 1u);
}

TEST_F(ProjectServiceTest, RankWithATimeBudgetSelectsWhatFitsAndNeverNothing) {
  service.ingest_cycle("alpha", uniform_cycle("c1", 5, {}));
  service.ingest_cycle("alpha", uniform_cycle("c2", 5, {}));
  PrioritizeRequest request;
  request.tests = {"t0", "t1", "t2", "t3", "t4"};
  request.time_budget = 1e9;
  const auto all = service.rank("alpha", request);
  ASSERT_TRUE(all.selected.has_value());
  EXPECT_EQ(*all.selected, 5u);
  request.time_budget = 0.0;
  const auto none = service.rank("alpha", request);
  ASSERT_TRUE(none.selected.has_value());
  EXPECT_EQ(*none.selected, 1u);  // nothing fits: the first test is taken (never an empty selection)
  ASSERT_TRUE(none.subset.has_value());
  EXPECT_TRUE(none.subset->forced_first);
  EXPECT_EQ(none.order.size(), 5u);  // the budget selects; it never truncates the order
  // Each test took 1 s: a budget of 2.5 s holds at most 2 of them and never more than with a bigger budget.
  request.time_budget = 2.5;
  const auto some = service.rank("alpha", request);
  ASSERT_TRUE(some.selected.has_value());
  EXPECT_LE(*some.selected, 5u);
  request.time_budget = 4.5;
  const auto more = service.rank("alpha", request);
  EXPECT_LE(*some.selected, *more.selected);
}

// An order a subset is cut from is ranked for its first failure (tcp::RankObjective): on a history where
// the whole order's rule comparison and the subset's disagree, a request with a budget (even one every test
// fits in) or a share below 1 gets the first-failure order; one without, a full run, or a share of 1, the
// whole order.
TEST_F(ProjectServiceTest, ASubsetIsCutFromTheOrderRankedForItsFirstFailure) {
  const testing::RateHistory history = testing::rate_history();
  PrioritizeRequest request;
  for (const std::string& name : history.names) request.tests.push_back(name);
  for (std::size_t cycle = 0; cycle < history.cycles.size(); ++cycle)
    service.ingest_cycle("alpha", cycle_request(cycle_name(cycle), history.cycles[cycle]));
  const auto model = stack.cache->get("alpha");
  ASSERT_TRUE(model);
  const tcp::AgentModel& agent = model->prioritizer.model();
  ASSERT_NE(tcp::smith_first(agent, tcp::RankObjective::all_failures),
            tcp::smith_first(agent, tcp::RankObjective::first_failure));
  const std::vector<std::string> names = request.tests.strings();
  const auto found = model->prioritizer.histories_of(names);
  const auto order_of = [&](tcp::RankObjective objective) {
    std::vector<std::string> order;
    for (std::size_t i : model->prioritizer.rank(names, found, tcp::ChangeSet{}, objective)) order.push_back(names[i]);
    return order;
  };
  const std::vector<std::string> whole = order_of(tcp::RankObjective::all_failures);
  const std::vector<std::string> first = order_of(tcp::RankObjective::first_failure);
  ASSERT_NE(whole, first);

  EXPECT_EQ(service.rank("alpha", request).order.strings(), whole);
  request.time_budget = 1e9;  // every test fits: the selection is the whole order, ranked for a subset
  const auto budget = service.rank("alpha", request);
  ASSERT_EQ(budget.selected, 8u);
  EXPECT_EQ(budget.order.strings(), first);
  request.time_budget.reset();
  request.subset.time_share = 1.0;  // a share of everything cuts nothing
  EXPECT_EQ(service.rank("alpha", request).order.strings(), whole);
  request.subset.time_share = 0.5;
  const auto half = service.rank("alpha", request);
  ASSERT_TRUE(half.selected.has_value());
  // The selected tests first, each part in the first-failure order.
  std::vector<std::string> selected(half.order.begin(), half.order.begin() + static_cast<std::ptrdiff_t>(*half.selected));
  std::vector<std::string> rest(half.order.begin() + static_cast<std::ptrdiff_t>(*half.selected), half.order.end());
  std::vector<std::string> by_first_failure = selected;
  by_first_failure.insert(by_first_failure.end(), rest.begin(), rest.end());
  const auto in_first_order = [&](const std::vector<std::string>& part) {
    std::vector<std::string> kept;
    for (const std::string& t : first)
      if (std::find(part.begin(), part.end(), t) != part.end()) kept.push_back(t);
    return kept;
  };
  EXPECT_EQ(selected, in_first_order(selected));
  EXPECT_EQ(rest, in_first_order(rest));
  request.subset.full = true;  // a full run is a whole order
  request.subset.full_reason = "asked";
  EXPECT_EQ(service.rank("alpha", request).order.strings(), whole);
}

TEST_F(ProjectServiceTest, RankRecentOfAnUnknownProjectIsProjectNotFound) {
  const auto e = service_error_of([&] { service.rank_recent("nobody", PrioritizeQuery{}); });
  EXPECT_EQ(e.status(), 404);
  EXPECT_EQ(e.code(), "project_not_found");
}

TEST_F(ProjectServiceTest, RankRecentRanksTheRecentTestsAndHonoursTheLimit) {
  service.ingest_cycle("alpha", uniform_cycle("c1", 4, {"t1"}));
  service.ingest_cycle("alpha", uniform_cycle("c2", 4, {"t1"}));
  PrioritizeQuery query;
  const auto all = service.rank_recent("alpha", query);
  EXPECT_EQ(all.model_version, 2u);
  std::vector<std::string> sorted = all.order.strings();
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(sorted, (std::vector<std::string>{"t0", "t1", "t2", "t3"}));
  query.limit = 2;
  const auto two = service.rank_recent("alpha", query);
  ASSERT_EQ(two.order.size(), 2u);
  EXPECT_EQ(two.order[0], all.order[0]);
  EXPECT_EQ(two.order[1], all.order[1]);
  query.cycle = "c3";
  service.rank_recent("alpha", query);
  ASSERT_TRUE(store.find_served_order("alpha", "c3").has_value());
}

TEST_F(ProjectServiceTest, RankRecentDropsTestsAbsentFromTheLastTenCyclesAndKeepsSkippedOnes) {
  service.ingest_cycle("alpha", cycle_request("c0", {result("old", Verdict::passed), result("t0", Verdict::passed)}));
  for (std::size_t k = 1; k < ProjectService::kRecentCycles; ++k) {
    service.ingest_cycle("alpha", cycle_request(cycle_name(k), {result("t0", Verdict::passed), result("sk", Verdict::skipped)}));
  }
  auto has = [](const RankResult& r, const std::string& name) {
    return std::find(r.order.begin(), r.order.end(), name) != r.order.end();
  };
  const auto ten = service.rank_recent("alpha", PrioritizeQuery{});
  EXPECT_TRUE(has(ten, "old"));  // still within the newest 10 cycles
  EXPECT_TRUE(has(ten, "sk"));
  service.ingest_cycle("alpha", cycle_request("c10", {result("t0", Verdict::passed), result("sk", Verdict::skipped)}));
  const auto eleven = service.rank_recent("alpha", PrioritizeQuery{});
  EXPECT_FALSE(has(eleven, "old"));
  EXPECT_TRUE(has(eleven, "sk"));  // skipped tests stay in
  EXPECT_TRUE(has(eleven, "t0"));
}

TEST_F(ProjectServiceTest, CycleReadsBackTheMergedResultsByName) {
  service.ingest_cycle("alpha", cycle_request("c1", {result("b", Verdict::passed, 2.0), result("a", Verdict::failed, 0.5),
                                                     result("a", Verdict::passed, 0.25)}));
  const auto found = service.cycle("alpha", "c1");
  EXPECT_EQ(found.cycle.client_id, "c1");
  EXPECT_EQ(found.cycle.tests, 2u);
  ASSERT_EQ(found.results.size(), 2u);
  EXPECT_EQ(found.results[0].test, "a");
  EXPECT_TRUE(found.results[0].flaky);  // failed then passed
  EXPECT_EQ(found.results[0].runs, 2u);
  EXPECT_EQ(found.results[1].test, "b");
  EXPECT_EQ(found.results[1].verdict, Verdict::passed);
  EXPECT_DOUBLE_EQ(found.results[1].duration, 2.0);
  EXPECT_EQ(found.results[1].runs, 1u);
}

TEST_F(ProjectServiceTest, CycleOfAnUnknownProjectOrCycleIsNotFound) {
  EXPECT_EQ(service_error_of([&] { service.cycle("nobody", "c1"); }).code(), "project_not_found");
  service.ingest_cycle("alpha", uniform_cycle("c1", 1, {}));
  const auto e = service_error_of([&] { service.cycle("alpha", "c9"); });
  EXPECT_EQ(e.status(), 404);
  EXPECT_EQ(e.code(), "cycle_not_found");
  EXPECT_EQ(service_error_of([&] { service.cycle("alpha", std::string("bad\x01id")); }).status(), 400);
}

TEST_F(ProjectServiceTest, SkippedTestsAreRecordedButNotScored) {
  // One failing test among skipped ones: scored alone its APFD is exactly 1 - 1/1 + 1/2 = 0.5.
  const auto r = service.ingest_cycle("alpha", cycle_request("c1", {result("s1", Verdict::skipped), result("f", Verdict::failed),
                                                                   result("s2", Verdict::skipped)}));
  EXPECT_EQ(r.cycle.tests, 3u);
  EXPECT_EQ(r.cycle.failures, 1u);
  EXPECT_EQ(r.learned.ranked_tests, 1u);
  ASSERT_TRUE(r.cycle.evaluation->apfd.has_value());
  EXPECT_DOUBLE_EQ(*r.cycle.evaluation->apfd, 0.5);
  const auto found = service.cycle("alpha", "c1");
  ASSERT_EQ(found.results.size(), 3u);
  EXPECT_EQ(found.results[1].test, "s1");
  EXPECT_EQ(found.results[1].verdict, Verdict::skipped);
  EXPECT_EQ(found.results[2].verdict, Verdict::skipped);
  // A cycle of nothing but skipped tests has nothing to score.
  const auto only = service.ingest_cycle("alpha", cycle_request("c2", {result("s1", Verdict::skipped)}));
  EXPECT_EQ(only.learned.ranked_tests, 0u);
  EXPECT_FALSE(only.cycle.evaluation->apfd.has_value());
}

TEST_F(ProjectServiceTest, ErrorVerdictsCountAsFailuresAndAnEmptyCycleStillCommits) {
  const auto r = service.ingest_cycle("alpha", cycle_request("c1", {result("e", Verdict::error), result("f", Verdict::failed),
                                                                   result("p", Verdict::passed)}));
  EXPECT_EQ(r.cycle.failures, 2u);
  EXPECT_EQ(r.learned.failures, 2u);
  EXPECT_EQ(service.cycle("alpha", "c1").results[0].verdict, Verdict::error);
  const auto empty = service.ingest_cycle("alpha", cycle_request("c2", {}));
  EXPECT_TRUE(empty.created);
  EXPECT_EQ(empty.cycle.tests, 0u);
  EXPECT_EQ(empty.cycle.model_version, 2u);
  EXPECT_FALSE(empty.cycle.evaluation->apfd.has_value());
  EXPECT_FALSE(service.ingest_cycle("alpha", cycle_request("c2", {})).created);
}

TEST_F(ProjectServiceTest, SummaryEvaluationsAndProjectsReflectTheCycles) {
  service.ingest_cycle("beta", uniform_cycle("c1", 3, {"t0"}));
  service.ingest_cycle("alpha", uniform_cycle("c1", 3, {"t0"}));
  service.ingest_cycle("alpha", uniform_cycle("c2", 3, {}));
  service.ingest_cycle("alpha", uniform_cycle("c3", 4, {"t0", "t3"}));

  const auto summary = service.summary("alpha");
  EXPECT_EQ(summary.counts.project, "alpha");
  EXPECT_EQ(summary.counts.cycles, 3u);
  EXPECT_EQ(summary.counts.tests, 4u);
  EXPECT_EQ(summary.counts.failures, 3u);
  EXPECT_EQ(summary.counts.model_version, 3u);
  ASSERT_TRUE(summary.counts.last_cycle.has_value());
  EXPECT_EQ(*summary.counts.last_cycle, "c3");
  EXPECT_TRUE(summary.evaluation.mean_apfd.has_value());

  const auto rows = service.evaluations("alpha", 100);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].cycle, "c1");
  EXPECT_EQ(rows[2].cycle, "c3");
  EXPECT_EQ(rows[2].failures, 2u);
  EXPECT_FALSE(rows[1].evaluation.apfd.has_value());  // no failures, no APFD
  const auto newest = service.evaluations("alpha", 2);
  ASSERT_EQ(newest.size(), 2u);
  EXPECT_EQ(newest[0].cycle, "c2");
  EXPECT_EQ(newest[1].cycle, "c3");

  const auto projects = service.projects();
  ASSERT_EQ(projects.size(), 2u);
  EXPECT_EQ(projects[0].project, "alpha");
  EXPECT_EQ(projects[1].project, "beta");
  EXPECT_EQ(projects[1].cycles, 1u);
  EXPECT_EQ(service_error_of([&] { service.evaluations("nobody", 10); }).code(), "project_not_found");
  EXPECT_EQ(service_error_of([&] { service.summary("nobody"); }).code(), "project_not_found");
}

TEST_F(ProjectServiceTest, DeleteProjectRemovesItAndItsModel) {
  service.ingest_cycle("alpha", uniform_cycle("c1", 3, {"t0"}));
  service.ingest_cycle("alpha", uniform_cycle("c2", 3, {"t0"}));
  service.delete_project("alpha");
  const auto e = service_error_of([&] { service.summary("alpha"); });
  EXPECT_EQ(e.status(), 404);
  EXPECT_EQ(e.code(), "project_not_found");
  EXPECT_EQ(stack.cache->get("alpha"), nullptr);
  EXPECT_TRUE(service.projects().empty());
  // Starting over trains from scratch: the same cycle id is new again and the model restarts at 1.
  const auto again = service.ingest_cycle("alpha", uniform_cycle("c1", 3, {"t1"}));
  EXPECT_TRUE(again.created);
  EXPECT_EQ(again.cycle.model_version, 1u);
}

TEST_F(ProjectServiceTest, DeleteOfAnUnknownProjectIsProjectNotFound) {
  const auto e = service_error_of([&] { service.delete_project("nobody"); });
  EXPECT_EQ(e.status(), 404);
  EXPECT_EQ(e.code(), "project_not_found");
}

TEST_F(ProjectServiceTest, InvalidProjectNameIsRefusedByEveryMethodBeforeAnythingIsWritten) {
  const std::vector<std::string> bad_names = {"", "-leading", "has space", "a/b", std::string(129, 'a'),
                                             std::string("nul\0x", 5)};
  for (const std::string& bad : bad_names) {
    SCOPED_TRACE(bad);
    const auto e = service_error_of([&] { service.ingest_cycle(bad, uniform_cycle("c1", 1, {})); });
    EXPECT_EQ(e.status(), 400);
    EXPECT_EQ(e.code(), "invalid_project");
    EXPECT_EQ(service_error_of([&] { service.rank(bad, PrioritizeRequest{}); }).code(), "invalid_project");
    EXPECT_EQ(service_error_of([&] { service.rank_recent(bad, PrioritizeQuery{}); }).code(), "invalid_project");
    EXPECT_EQ(service_error_of([&] { service.cycle(bad, "c1"); }).code(), "invalid_project");
    EXPECT_EQ(service_error_of([&] { service.summary(bad); }).code(), "invalid_project");
    EXPECT_EQ(service_error_of([&] { service.evaluations(bad, 1); }).code(), "invalid_project");
    EXPECT_EQ(service_error_of([&] { service.delete_project(bad); }).code(), "invalid_project");
  }
  EXPECT_TRUE(service.projects().empty());
  EXPECT_EQ(stack.cache->size(), 0u);
}

TEST_F(ProjectServiceTest, ReadyAndDatabaseBytesAnswerForAnOpenStore) {
  EXPECT_TRUE(service.ready());
  service.ingest_cycle("alpha", uniform_cycle("c1", 3, {}));
  EXPECT_GT(service.database_bytes(), 0u);
  EXPECT_EQ(service.cache_stats().projects, 1u);
}

// Cycles with varied failures and durations over enough tests that pair sampling matters.
CycleRequest varied_cycle(std::size_t k) {
  std::vector<tcp::TestResult> results;
  for (std::size_t i = 0; i < 40; ++i) {
    std::string name = "suite.T";
    name.append(std::to_string(i));
    const bool fails = (i * 7 + k * 3) % 11 == 0 || (i % 5 == k % 5);
    results.push_back(result(name, fails ? Verdict::failed : Verdict::passed, 0.1 + static_cast<double>((i * 13 + k) % 17)));
  }
  return cycle_request(cycle_name(k), std::move(results));
}

TEST_F(ProjectServiceTest, TheCachedModelAlwaysEqualsTheCommittedOne) {
  for (std::size_t k = 0; k < 5; ++k) {
    service.ingest_cycle("alpha", varied_cycle(k));
    const auto state = store.load_project_state("alpha");
    ASSERT_TRUE(state.has_value() && state->model.has_value());
    const ProjectModelPtr cached = stack.cache->get("alpha");
    ASSERT_NE(cached, nullptr);
    EXPECT_EQ(cached->version, state->model->version);
    // What a load rebuilds (the checkpoint with the deltas after it) is the cached model.
    EXPECT_EQ(cached->prioritizer.model().to_bytes(), project_model_from(*state).prioritizer.model().to_bytes())
        << "after cycle " << k;
    EXPECT_EQ(cached->prioritizer.cycles_seen(), state->cycles_seen);
  }
}

// Between checkpoints a commit stores the model's delta on the cycle row (ProjectModel, model_checkpoint_due):
// over enough cycles some commits are deltas and a later checkpoint supersedes them, and at every cycle
// the model a load rebuilds, and the checkpoint bookkeeping it derives, are the cached ones.
TEST_F(ProjectServiceTest, CommitsBetweenCheckpointsStoreDeltasThatRebuildTheCachedModel) {
  std::size_t longest_log = 0, checkpoints_after_deltas = 0, previous_log = 0;
  for (std::size_t k = 0; k < 40; ++k) {
    service.ingest_cycle("alpha", varied_cycle(k));
    const auto state = store.load_project_state("alpha");
    ASSERT_TRUE(state.has_value() && state->model.has_value());
    const ProjectModelPtr cached = stack.cache->get("alpha");
    const ProjectModel loaded = project_model_from(*state);
    ASSERT_EQ(loaded.prioritizer.model(), cached->prioritizer.model()) << "after cycle " << k;
    EXPECT_EQ(loaded.model_checkpoint_bytes, cached->model_checkpoint_bytes) << "after cycle " << k;
    EXPECT_EQ(loaded.model_delta_bytes, cached->model_delta_bytes) << "after cycle " << k;
    EXPECT_EQ(loaded.model_deltas, cached->model_deltas) << "after cycle " << k;
    EXPECT_EQ(state->model_log.size(), cached->model_deltas);
    EXPECT_EQ(state->model->checkpoint_version + state->model_log.size(), state->model->version);
    // The bounds hold: the deltas never outgrow kModelDeltaShare checkpoints.
    EXPECT_LE(cached->model_delta_bytes, kModelDeltaShare * cached->model_checkpoint_bytes);
    longest_log = std::max(longest_log, state->model_log.size());
    if (previous_log > 0 && state->model_log.empty()) ++checkpoints_after_deltas;
    previous_log = state->model_log.size();
  }
  EXPECT_GE(longest_log, 3u);
  EXPECT_GE(checkpoints_after_deltas, 1u);
}

// A delta that does not decode, or a cycle after the checkpoint without one, is damage: the load
// refuses it with a DecodeError (which the repository turns into a repair), never a model missing a cycle.
TEST_F(ProjectServiceTest, ADamagedOrMissingDeltaIsRefusedOnLoad) {
  // Until a few cycles have grown the model, a cycle's delta is more than half of it: a checkpoint.
  std::optional<store::ProjectState> state;
  for (std::size_t k = 0; k < 40 && !(state && state->model_log.size() >= 2); ++k) {
    service.ingest_cycle("alpha", varied_cycle(k));
    state = store.load_project_state("alpha");
  }
  ASSERT_TRUE(state && state->model && state->model_log.size() >= 2);
  auto flipped = *state;
  flipped.model_log.back().delta[flipped.model_log.back().delta.size() / 2] ^= 0x08;
  EXPECT_THROW(project_model_from(flipped), tcp::DecodeError);
  auto missing = *state;
  missing.model_log.back().delta.clear();
  EXPECT_THROW(project_model_from(missing), tcp::DecodeError);
  auto gap = *state;
  gap.model_log.erase(gap.model_log.begin());
  EXPECT_THROW(project_model_from(gap), tcp::DecodeError);
  EXPECT_NO_THROW(project_model_from(*state));
}

TEST_F(ProjectServiceTest, ARestartBetweenCyclesTrainsTheSameModelAsNoRestart) {
  ServerStack other;  // a second database: the same cycles, with the daemon restarted halfway
  for (std::size_t k = 0; k < 6; ++k) service.ingest_cycle("alpha", varied_cycle(k));
  for (std::size_t k = 0; k < 3; ++k) other.service->ingest_cycle("alpha", varied_cycle(k));
  {
    StoreModelRepository repository(*other.store);
    ModelCache cache(repository);
    ProjectService restarted(*other.store, cache);
    for (std::size_t k = 3; k < 6; ++k) restarted.ingest_cycle("alpha", varied_cycle(k));
  }
  const auto continuous = store.load_project_state("alpha");
  const auto resumed = other.store->load_project_state("alpha");
  ASSERT_TRUE(continuous && continuous->model && resumed && resumed->model);
  EXPECT_EQ(resumed->model->version, continuous->model->version);
  EXPECT_EQ(project_model_from(*resumed).prioritizer.model().to_bytes(),
            project_model_from(*continuous).prioritizer.model().to_bytes());
  // The restarted daemon derived the same checkpoint bookkeeping from the stored deltas.
  EXPECT_EQ(resumed->model->checkpoint_seq, continuous->model->checkpoint_seq);
  EXPECT_EQ(resumed->model->model_blob, continuous->model->model_blob);
  ASSERT_EQ(resumed->histories.size(), continuous->histories.size());
  for (std::size_t i = 0; i < resumed->histories.size(); ++i) {
    EXPECT_EQ(resumed->histories[i].test, continuous->histories[i].test);
    EXPECT_EQ(resumed->histories[i].history, continuous->histories[i].history) << resumed->histories[i].test;
  }
  // And the evaluations the two recorded agree cycle by cycle.
  const auto a = service.evaluations("alpha", 100);
  StoreModelRepository repository(*other.store);
  ModelCache cache(repository);
  const auto b = ProjectService(*other.store, cache).evaluations("alpha", 100);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].evaluation.apfd, b[i].evaluation.apfd) << a[i].cycle;
    EXPECT_EQ(a[i].evaluation.nrpa, b[i].evaluation.nrpa) << a[i].cycle;
  }
}

TEST_F(ProjectServiceTest, ARestartedServiceRanksLikeTheOneThatTrained) {
  for (std::size_t i = 0; i < 3; ++i) service.ingest_cycle("alpha", uniform_cycle(cycle_name(i), 6, {"t4"}));
  PrioritizeRequest request;
  request.tests = {"t0", "t1", "t2", "t3", "t4", "t5"};
  const auto before = service.rank("alpha", request);
  // A second cache over the same store loads the committed model from the database.
  StoreModelRepository repository(store);
  ModelCache cache(repository);
  ProjectService restarted(store, cache);
  const auto after = restarted.rank("alpha", request);
  EXPECT_EQ(after.model_version, before.model_version);
  EXPECT_EQ(after.order, before.order);
}

TEST_F(ProjectServiceTest, TheLongestAcceptedDurationsKeepEveryFigureFinite) {
  // 10,000 tests of the longest accepted duration each: the sums reach 1e11 s, far from overflow.
  std::vector<tcp::TestResult> results;
  for (int i = 0; i < 10000; ++i) {
    results.push_back(result(std::string("t").append(std::to_string(i)), i % 7 == 0 ? Verdict::failed : Verdict::passed, kMaxDurationSeconds));
  }
  for (int c = 1; c <= 2; ++c) {
    const IngestResult r = service.ingest_cycle("huge", cycle_request(std::to_string(c), results));
    ASSERT_TRUE(r.created);
    ASSERT_TRUE(r.cycle.evaluation);
    const store::Evaluation& e = *r.cycle.evaluation;
    for (const auto& v : {e.apfd, e.apfdc, e.nrpa, e.first_failure_seconds}) {
      ASSERT_TRUE(v.has_value());
      EXPECT_TRUE(std::isfinite(*v));
    }
    ASSERT_TRUE(e.baseline);
    EXPECT_TRUE(std::isfinite(*e.baseline->scores.apfdc));
  }
  const auto summary = service.summary("huge");
  EXPECT_TRUE(std::isfinite(*summary.evaluation.mean_apfdc));
  PrioritizeRequest request;
  request.tests = {"t0", "t1", "t7"};
  request.time_budget = kMaxTimeBudgetSeconds;
  EXPECT_EQ(service.rank("huge", request).selected, 3u);
}

}  // namespace
}  // namespace qprio::server
