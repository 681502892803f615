// Round trip of every Store function, on a real SQLite file and a real PostgreSQL database.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "server/store/store.h"
#include "tests/support/store_fixture.h"

namespace qprio::store {
namespace {

class StoreRoundTrip : public qprio::testing::StoreContract {};
INSTANTIATE_STORE_CONTRACT(StoreRoundTrip);

using qprio::testing::create_project;
using qprio::testing::make_cycle;
using qprio::testing::StoreContract;
using qprio::testing::stored_cycle;
using qprio::testing::test_name;

TEST_P(StoreRoundTrip, SavingEmptySettingsCreatesTheProjectOnce) {
  const auto opened = open();
  Store& store = *opened;
  EXPECT_FALSE(store.project_exists("alpha"));
  create_project(store, "alpha");
  create_project(store, "alpha");
  create_project(store, "beta");
  EXPECT_TRUE(store.project_exists("alpha"));
  const auto projects = store.list_projects();
  ASSERT_EQ(projects.size(), 2u);
  EXPECT_EQ(projects[0].project, "alpha");
  EXPECT_EQ(projects[0].cycles, 0u);
  EXPECT_EQ(projects[1].project, "beta");
  EXPECT_FALSE(store.project_settings("alpha")->full_every.has_value());
}

TEST_P(StoreRoundTrip, ShadowBaselineAndFirstFailureTimesRoundTrip) {
  const auto opened = open();
  Store& store = *opened;
  auto cycle = make_cycle("alpha", "build-1", 10, 1);
  cycle.evaluation.first_failure_seconds = 1.25;
  BaselineEvaluation baseline;
  baseline.name.assign("latest_failure");
  baseline.scores = OrderScores{0.5, 0.25, 0.8, 3.5};
  cycle.evaluation.baseline = std::move(baseline);
  ASSERT_TRUE(store.commit_cycle(cycle).committed);
  const auto found = stored_cycle(store, "alpha", "build-1");
  ASSERT_TRUE(found && found->evaluation && found->evaluation->baseline);
  EXPECT_EQ(found->evaluation->first_failure_seconds, 1.25);
  EXPECT_EQ(found->evaluation->baseline->name, "latest_failure");
  EXPECT_EQ(found->evaluation->baseline->scores.apfd, 0.5);
  EXPECT_EQ(found->evaluation->baseline->scores.apfdc, 0.25);
  EXPECT_EQ(found->evaluation->baseline->scores.nrpa, 0.8);
  EXPECT_EQ(found->evaluation->baseline->scores.first_failure_seconds, 3.5);
  const auto rows = store.evaluations("alpha", 10);
  ASSERT_TRUE(rows && rows->size() == 1);
  ASSERT_TRUE(rows->front().evaluation.baseline);
  EXPECT_EQ(rows->front().evaluation.baseline->scores.apfdc, 0.25);
  const auto summary = store.project_summary("alpha");
  ASSERT_TRUE(summary);
  EXPECT_EQ(summary->evaluation.mean_baseline_apfdc, 0.25);
  EXPECT_EQ(summary->evaluation.mean_baseline_nrpa, 0.8);
}

TEST_P(StoreRoundTrip, CommittedCycleIsFoundWithItsAnswer) {
  const auto opened = open();
  Store& store = *opened;
  const auto cycle = make_cycle("alpha", "build-1", 10, 1);
  const auto outcome = store.commit_cycle(cycle);
  ASSERT_TRUE(outcome.committed);
  EXPECT_EQ(outcome.cycle.seq, 1u);

  const auto found = stored_cycle(store, "alpha", "build-1");
  ASSERT_TRUE(found.has_value());
  EXPECT_EQ(found->project, "alpha");
  EXPECT_EQ(found->client_id, "build-1");
  EXPECT_EQ(found->seq, 1u);
  EXPECT_EQ(found->content_hash, "hash-build-1");
  EXPECT_EQ(found->tests, 10u);
  EXPECT_EQ(found->failures, 4u);  // tests 0, 3, 6, 9
  EXPECT_EQ(found->model_version, 1u);
  EXPECT_EQ(found->created_at_ms, outcome.cycle.created_at_ms);
  ASSERT_TRUE(found->evaluation.has_value());
  EXPECT_DOUBLE_EQ(*found->evaluation->apfd, 0.75);
  EXPECT_DOUBLE_EQ(*found->evaluation->apfdc, 0.7);
  EXPECT_DOUBLE_EQ(*found->evaluation->nrpa, 0.9);
  EXPECT_EQ(found->evaluation->source, EvaluationSource::model);

  EXPECT_FALSE(stored_cycle(store, "alpha", "build-2").has_value());
  EXPECT_FALSE(stored_cycle(store, "nobody", "build-1").has_value());
}

TEST_P(StoreRoundTrip, CycleResultsReadBackOneCycleByTestName) {
  const auto opened = open();
  Store& store = *opened;
  const auto cycle = make_cycle("alpha", "build-1", 12, 1);
  ASSERT_TRUE(store.commit_cycle(cycle).committed);
  auto next = make_cycle("alpha", "build-2", 5, 2, 2);
  next.base_model_version = 1;
  ASSERT_TRUE(store.commit_cycle(next).committed);
  ASSERT_TRUE(store.commit_cycle(make_cycle("beta", "build-1", 3, 1)).committed);

  const auto got = store.cycle_results("alpha", "build-1");
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->cycle.client_id, "build-1");
  EXPECT_EQ(got->cycle.tests, 12u);
  EXPECT_EQ(got->cycle.model_version, 1u);
  auto expected = cycle.results;
  std::sort(expected.begin(), expected.end(), [](const auto& a, const auto& b) { return a.test < b.test; });
  ASSERT_EQ(got->results.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(got->results[i].test, expected[i].test) << i;
    EXPECT_EQ(got->results[i].verdict, expected[i].verdict) << i;
    EXPECT_DOUBLE_EQ(got->results[i].duration, expected[i].duration) << i;
    EXPECT_EQ(got->results[i].flaky, expected[i].flaky) << i;
    EXPECT_EQ(got->results[i].runs, expected[i].runs) << i;
  }
  EXPECT_EQ(store.cycle_results("alpha", "build-2")->results.size(), 5u);
  EXPECT_FALSE(store.cycle_results("alpha", "build-3").has_value());
  EXPECT_FALSE(store.cycle_results("nobody", "build-1").has_value());
}

TEST_P(StoreRoundTrip, NullMetricsStayNull) {
  const auto opened = open();
  Store& store = *opened;
  auto cycle = make_cycle("alpha", "green", 5, 1, 0);
  ASSERT_EQ(cycle.failures, 0u);
  cycle.evaluation.source = EvaluationSource::served;
  store.commit_cycle(cycle);
  const auto found = stored_cycle(store, "alpha", "green");
  ASSERT_TRUE(found && found->evaluation);
  EXPECT_FALSE(found->evaluation->apfd.has_value());
  EXPECT_FALSE(found->evaluation->apfdc.has_value());
  EXPECT_DOUBLE_EQ(*found->evaluation->nrpa, 0.9);
  EXPECT_EQ(found->evaluation->source, EvaluationSource::served);
}

TEST_P(StoreRoundTrip, ProjectStateRestoresModelAndHistories) {
  const auto opened = open();
  Store& store = *opened;
  EXPECT_FALSE(store.load_project_state("alpha").has_value());
  create_project(store, "alpha");
  const auto empty = store.load_project_state("alpha");
  ASSERT_TRUE(empty.has_value());
  EXPECT_FALSE(empty->model.has_value());
  EXPECT_TRUE(empty->histories.empty());
  EXPECT_EQ(empty->cycles_seen, 0u);

  store.commit_cycle(make_cycle("alpha", "c1", 4, 1));
  auto second = make_cycle("alpha", "c2", 6, 2);
  second.model.cycles_seen = 2;
  store.commit_cycle(second);

  const auto state = store.load_project_state("alpha");
  ASSERT_TRUE(state && state->model);
  EXPECT_EQ(state->model->version, 2u);
  EXPECT_EQ(state->model->model_blob, second.model.model_blob);
  EXPECT_EQ(state->model->hyperparameters, second.model.hyperparameters);
  EXPECT_EQ(state->cycles_seen, 2u);
  EXPECT_EQ(state->last_seq, 2u);
  ASSERT_EQ(state->histories.size(), 6u);
  // Ordered by name; every history is the newest upsert.
  for (std::size_t i = 1; i < state->histories.size(); ++i) {
    EXPECT_LT(state->histories[i - 1].test, state->histories[i].test);
  }
  for (const auto& h : state->histories) {
    const auto& expected = *std::find_if(second.histories.begin(), second.histories.end(),
                                         [&](const TestHistoryRecord& f) { return f.test == h.test; });
    EXPECT_EQ(h.history, expected.history) << h.test;
    EXPECT_EQ(h.runs, expected.runs);
    EXPECT_EQ(h.last_verdict, expected.last_verdict);
    EXPECT_DOUBLE_EQ(h.expected_duration, expected.expected_duration);
    EXPECT_EQ(h.last_seen_seq, 2u);
  }
}

TEST_P(StoreRoundTrip, RecentTestsCoverTheNewestCycles) {
  const auto opened = open();
  Store& store = *opened;
  EXPECT_TRUE(store.recent_tests("alpha", 10).empty());
  // Cycle k runs tests k .. k+2, so old tests drop out of the recent window.
  for (std::size_t k = 0; k < 5; ++k) {
    NewCycle c;
    c.project = "alpha";
    c.client_id = qprio::testing::numbered("c", static_cast<std::uint64_t>(k));
    c.content_hash = c.client_id;
    c.tests = 3;
    c.model.version = k + 1;
    for (std::size_t i = k; i < k + 3; ++i) {
      ResultRecord r;
      r.test = test_name(i);
      c.results.push_back(r);
    }
    store.commit_cycle(c);
  }
  EXPECT_EQ(store.recent_tests("alpha", 1), (std::vector<std::string>{test_name(4), test_name(5), test_name(6)}));
  EXPECT_EQ(store.recent_tests("alpha", 2).size(), 4u);
  EXPECT_EQ(store.recent_tests("alpha", 100).size(), 7u);
  EXPECT_TRUE(store.recent_tests("alpha", 0).empty());
}

TEST_P(StoreRoundTrip, ServedOrderRoundTripsAndIsReplaced) {
  const auto opened = open();
  Store& store = *opened;
  EXPECT_FALSE(store.find_served_order("alpha", "c1").has_value());
  const std::vector<std::string> first = {"b", "a", "caf\xc3\xa9 \"quoted\"\nline", "c"};
  store.save_served_order("alpha", "c1", first, 3, {});
  EXPECT_TRUE(store.project_exists("alpha"));
  auto served = store.find_served_order("alpha", "c1");
  ASSERT_TRUE(served.has_value());
  EXPECT_EQ(served->order, first);
  EXPECT_EQ(served->model_version, 3u);

  const std::vector<std::string> second = {"c", "b"};
  store.save_served_order("alpha", "c1", second, 4, {});
  served = store.find_served_order("alpha", "c1");
  ASSERT_TRUE(served.has_value());
  EXPECT_EQ(served->order, second);
  EXPECT_EQ(served->model_version, 4u);
  EXPECT_FALSE(store.find_served_order("alpha", "c2").has_value());

  store.save_served_order("alpha", "empty", {}, 4, {});
  EXPECT_TRUE(store.find_served_order("alpha", "empty")->order.empty());
}

TEST_P(StoreRoundTrip, ChangedFilesEvidenceAndWhetherTheyMovedTheOrderRoundTrip) {
  const auto opened = open();
  Store& store = *opened;
  auto first = make_cycle("alpha", "c1", 5, 1);
  first.changed_files = {"src/caf\xc3\xa9 \"quoted\".c", "src/lib/b.c", "z.txt"};
  first.model.change_evidence = Blob{7, 8, 9};
  first.evaluation.change_moved_order = true;
  ASSERT_TRUE(store.commit_cycle(first).committed);
  const auto read = store.cycle_results("alpha", "c1");
  ASSERT_TRUE(read);
  EXPECT_EQ(read->changed_files, first.changed_files);
  ASSERT_TRUE(read->cycle.evaluation);
  EXPECT_EQ(read->cycle.evaluation->change_moved_order, true);
  EXPECT_EQ(store.load_project_state("alpha")->model->change_evidence, (Blob{7, 8, 9}));
  EXPECT_EQ(store.load_project_state("alpha")->model->change_evidence_seq, 1u);  // a checkpoint as of cycle 1
  EXPECT_TRUE(store.load_project_state("alpha")->change_log.empty());

  // A cycle whose model record carries no evidence keeps the stored blob; one without changes has none.
  auto second = make_cycle("alpha", "c2", 5, 2);
  ASSERT_TRUE(store.commit_cycle(second).committed);
  EXPECT_EQ(store.load_project_state("alpha")->model->change_evidence, (Blob{7, 8, 9}));
  EXPECT_TRUE(store.cycle_results("alpha", "c2")->changed_files.empty());
  EXPECT_FALSE(stored_cycle(store, "alpha", "c2")->evaluation->change_moved_order);

  auto third = make_cycle("alpha", "c3", 5, 3);
  third.changed_files = {"a.c"};
  third.change_failures = {0, 3};
  third.evaluation.change_moved_order = false;
  ASSERT_TRUE(store.commit_cycle(third).committed);
  // Not a checkpoint: the blob of cycle 1 stays, and cycle 3's row says what it taught.
  {
    const auto state = store.load_project_state("alpha");
    ASSERT_TRUE(state && state->model);
    EXPECT_EQ(state->model->change_evidence, (Blob{7, 8, 9}));
    EXPECT_EQ(state->model->change_evidence_seq, 1u);
    ASSERT_EQ(state->change_log.size(), 1u);
    EXPECT_EQ(state->change_log[0].seq, 3u);
    EXPECT_EQ(state->change_log[0].changed_files, third.changed_files);
    EXPECT_EQ(state->change_log[0].failures, (std::vector<std::uint32_t>{0, 3}));
  }
  auto fourth = make_cycle("alpha", "c4", 5, 4);
  fourth.changed_files = {"b.c"};
  fourth.model.change_evidence = Blob{1};
  ASSERT_TRUE(store.commit_cycle(fourth).committed);
  EXPECT_EQ(store.load_project_state("alpha")->model->change_evidence, (Blob{1}));
  EXPECT_EQ(store.load_project_state("alpha")->model->change_evidence_seq, 4u);
  EXPECT_TRUE(store.load_project_state("alpha")->change_log.empty());

  const auto series = store.cycle_series("alpha", 10);
  ASSERT_TRUE(series && series->size() == 4);
  EXPECT_EQ((*series)[0].changed_files, 3u);
  EXPECT_EQ((*series)[0].evaluation.change_moved_order, true);
  EXPECT_EQ((*series)[1].changed_files, 0u);
  EXPECT_FALSE((*series)[1].evaluation.change_moved_order);
  EXPECT_EQ((*series)[2].changed_files, 1u);
  EXPECT_EQ((*series)[2].evaluation.change_moved_order, false);
  const auto evaluations = store.evaluations("alpha", 10);
  ASSERT_TRUE(evaluations && evaluations->size() == 4);
  EXPECT_EQ(evaluations->front().evaluation.change_moved_order, true);

  // The repair path replaces the evidence as given, also by none.
  const auto version = store.model_version("alpha");
  ASSERT_TRUE(version);
  ModelRecord rebuilt = make_cycle("alpha", "x", 0, *version + 1).model;
  ASSERT_TRUE(store.replace_model_and_histories("alpha", *version, rebuilt, {}));
  EXPECT_TRUE(store.load_project_state("alpha")->model->change_evidence.empty());
  EXPECT_EQ(store.load_project_state("alpha")->model->change_evidence_seq, 4u);  // as of the newest cycle

  // The retained history hands each cycle's changed files to a replay.
  std::vector<std::vector<std::string>> replayed;
  store.for_each_retained_cycle("alpha", [&](const CycleResults& c) { replayed.push_back(c.changed_files); });
  ASSERT_EQ(replayed.size(), 4u);
  EXPECT_EQ(replayed[0], first.changed_files);
  EXPECT_TRUE(replayed[1].empty());
  EXPECT_EQ(replayed[2], third.changed_files);
  EXPECT_EQ(replayed[3], fourth.changed_files);
}

TEST_P(StoreRoundTrip, HistoriesComeBackInTheirModelIdOrder) {
  const auto opened = open();
  Store& store = *opened;
  auto cycle = make_cycle("alpha", "c1", 4, 1);
  // Learned in the order 3, 1, 0, 2 (ids 0..3): not their name order.
  const std::vector<std::uint64_t> ids = {2, 1, 3, 0};
  for (std::size_t i = 0; i < cycle.histories.size(); ++i) cycle.histories[i].model_id = ids[i];
  ASSERT_TRUE(store.commit_cycle(cycle).committed);
  const auto state = store.load_project_state("alpha");
  ASSERT_TRUE(state);
  std::vector<std::string> names;
  for (const auto& h : state->histories) names.push_back(h.test);
  EXPECT_EQ(names, (std::vector<std::string>{test_name(3), test_name(1), test_name(0), test_name(2)}));
  EXPECT_EQ(state->histories.front().model_id, 0u);
  EXPECT_EQ(state->histories.back().model_id, 3u);
  // A later commit moves a test's id with its row; a repair writes the rebuilt ids.
  auto again = make_cycle("alpha", "c2", 1, 2);
  again.histories[0].model_id = 7;
  ASSERT_TRUE(store.commit_cycle(again).committed);
  EXPECT_EQ(store.load_project_state("alpha")->histories.back().test, test_name(0));
  std::vector<TestHistoryRecord> rebuilt = state->histories;
  for (std::size_t i = 0; i < rebuilt.size(); ++i) rebuilt[i].model_id = rebuilt.size() - 1 - i;
  ASSERT_TRUE(store.replace_model_and_histories("alpha", 2, make_cycle("alpha", "x", 0, 3).model, rebuilt));
  names.clear();
  const auto repaired = store.load_project_state("alpha");
  ASSERT_TRUE(repaired);
  for (const auto& h : repaired->histories) names.push_back(h.test);
  EXPECT_EQ(names, (std::vector<std::string>{test_name(2), test_name(0), test_name(1), test_name(3)}));
}

TEST_P(StoreRoundTrip, ServedOrderKeepsItsChangedFilesAndThePendingChangeIsTheNewestUnposted) {
  const auto opened = open();
  Store& store = *opened;
  EXPECT_FALSE(store.pending_change("alpha"));
  const std::vector<std::string> order = {"b", "a"};
  const std::vector<std::string> files = {"lib/x.py", "tests/test_a.py"};
  store.save_served_order("alpha", "c1", order, 0, files);
  auto served = store.find_served_order("alpha", "c1");
  ASSERT_TRUE(served);
  EXPECT_EQ(served->order, order);
  EXPECT_EQ(served->changed_files, files);
  auto pending = store.pending_change("alpha");
  ASSERT_TRUE(pending);
  EXPECT_EQ(pending->cycle, "c1");
  EXPECT_EQ(pending->changed_files, files);

  // Served again without files: the newest call's (none) count.
  store.save_served_order("alpha", "c1", order, 0, {});
  EXPECT_TRUE(store.find_served_order("alpha", "c1")->changed_files.empty());
  store.save_served_order("alpha", "c1", order, 0, files);

  // Once its cycle is posted, an order is no longer pending.
  ASSERT_TRUE(store.commit_cycle(make_cycle("alpha", "c1", 3, 1)).committed);
  EXPECT_FALSE(store.pending_change("alpha"));
  EXPECT_FALSE(store.pending_change("nobody"));
}

TEST_P(StoreRoundTrip, ListAndSummaryCountEverything) {
  const auto opened = open();
  Store& store = *opened;
  EXPECT_TRUE(store.list_projects().empty());
  EXPECT_FALSE(store.project_summary("alpha").has_value());

  store.commit_cycle(make_cycle("beta", "b1", 3, 1));     // failures: test 0
  store.commit_cycle(make_cycle("alpha", "a1", 10, 1));   // 4 failures
  auto a2 = make_cycle("alpha", "a2", 12, 2);             // 4 failures, 12 tests
  a2.evaluation.apfd = 0.25;
  a2.evaluation.apfdc = std::nullopt;
  a2.evaluation.nrpa = 0.5;
  store.commit_cycle(a2);
  store.commit_cycle(make_cycle("alpha", "a3", 2, 3, 0));  // no failures: apfd null
  create_project(store, "gamma");

  const auto projects = store.list_projects();
  ASSERT_EQ(projects.size(), 3u);
  EXPECT_EQ(projects[0].project, "alpha");
  EXPECT_EQ(projects[0].cycles, 3u);
  EXPECT_EQ(projects[0].tests, 12u);
  EXPECT_EQ(projects[0].failures, 8u);
  EXPECT_EQ(projects[0].model_version, 3u);
  EXPECT_EQ(projects[0].last_cycle, "a3");
  EXPECT_EQ(projects[1].project, "beta");
  EXPECT_EQ(projects[1].failures, 1u);
  EXPECT_EQ(projects[2].project, "gamma");
  EXPECT_EQ(projects[2].cycles, 0u);
  EXPECT_FALSE(projects[2].last_cycle.has_value());
  EXPECT_EQ(projects[2].model_version, 0u);

  const auto summary = store.project_summary("alpha");
  ASSERT_TRUE(summary.has_value());
  EXPECT_EQ(summary->counts.cycles, 3u);
  EXPECT_EQ(summary->counts.tests, 12u);
  EXPECT_EQ(summary->counts.failures, 8u);
  EXPECT_EQ(summary->counts.model_version, 3u);
  EXPECT_EQ(summary->counts.last_cycle, "a3");
  EXPECT_EQ(summary->evaluation.cycles, 3u);
  EXPECT_DOUBLE_EQ(*summary->evaluation.mean_apfd, (0.75 + 0.25) / 2);  // a3 has none
  EXPECT_DOUBLE_EQ(*summary->evaluation.mean_apfdc, 0.7);               // only a1 has one
  EXPECT_DOUBLE_EQ(*summary->evaluation.mean_nrpa, (0.9 + 0.5 + 0.9) / 3);

  const auto gamma = store.project_summary("gamma");
  ASSERT_TRUE(gamma.has_value());
  EXPECT_EQ(gamma->evaluation.cycles, 0u);
  EXPECT_FALSE(gamma->evaluation.mean_apfd.has_value());
  EXPECT_FALSE(gamma->evaluation.mean_nrpa.has_value());
}

TEST_P(StoreRoundTrip, EvaluationsAreTheNewestOldestFirst) {
  const auto opened = open();
  Store& store = *opened;
  EXPECT_FALSE(store.evaluations("alpha", 10).has_value());
  for (int k = 1; k <= 5; ++k) {
    auto c = make_cycle("alpha", std::string("c").append(std::to_string(k)), static_cast<std::size_t>(k + 1), static_cast<std::uint64_t>(k));
    c.evaluation.nrpa = 0.1 * k;
    store.commit_cycle(c);
  }
  const auto all = store.evaluations("alpha", 100);
  ASSERT_TRUE(all.has_value());
  ASSERT_EQ(all->size(), 5u);
  EXPECT_EQ(all->front().cycle, "c1");
  EXPECT_EQ(all->back().cycle, "c5");

  const auto newest = store.evaluations("alpha", 2);
  ASSERT_TRUE(newest.has_value());
  ASSERT_EQ(newest->size(), 2u);
  EXPECT_EQ((*newest)[0].cycle, "c4");
  EXPECT_EQ((*newest)[0].tests, 5u);
  EXPECT_EQ((*newest)[0].failures, 2u);
  EXPECT_DOUBLE_EQ(*(*newest)[0].evaluation.nrpa, 0.4);
  EXPECT_EQ((*newest)[1].cycle, "c5");
}

TEST_P(StoreRoundTrip, PingAndDatabaseSize) {
  const auto opened = open();
  Store& store = *opened;
  EXPECT_NO_THROW(store.ping());
  const auto before = store.database_size();
  EXPECT_GT(before.main_bytes, 0u);
  store.commit_cycle(make_cycle("alpha", "c1", 500, 1));
  const auto after = store.database_size();
  EXPECT_GT(after.total(), before.total());
}

TEST_P(StoreRoundTrip, DataSurvivesReopen) {
  const auto cycle = make_cycle("alpha", "c1", 50, 7);
  open()->commit_cycle(cycle);
  const auto opened = open();
  Store& store = *opened;
  const auto state = store.load_project_state("alpha");
  ASSERT_TRUE(state && state->model);
  EXPECT_EQ(state->model->version, 7u);
  EXPECT_EQ(state->model->model_blob, cycle.model.model_blob);
  EXPECT_EQ(state->histories.size(), 50u);
  EXPECT_TRUE(stored_cycle(store, "alpha", "c1").has_value());
}

}  // namespace
}  // namespace qprio::store
