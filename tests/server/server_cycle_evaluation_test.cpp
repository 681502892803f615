// evaluate_cycle: which order a cycle is scored in (the executed order, then the served one, then the
// model's, each filling in what the one before left out), its scores and detection points beside the
// shadow baseline's and the optimal order's, a cycle without failures, tests the model has never seen,
// tests an order names that the cycle skipped or lacks, and the change: whether it moved the model's
// order, the tests an order left out ranked with it, and signals read by the caller giving what reading
// the change here gives. Real prioritizers trained on small seeded cycles; no store.
#include <gtest/gtest.h>

#include <algorithm>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/tcp/change_set.h"
#include "core/tcp/history_rules.h"
#include "core/tcp/prioritizer.h"
#include "core/tcp/result.h"
#include "server/service/cycle_evaluation.h"
#include "server/store/records.h"
#include "tests/support/learned_project.h"

namespace qprio::server {
namespace {

using server::evaluate_cycle;

// The evaluation of a cycle that ran on no change, each name looked up in the model.
store::Evaluation evaluate_cycle(std::span<const tcp::MergedResult> cycle, const std::optional<store::ServedOrder>& served,
                                 const tcp::Prioritizer& model) {
  std::vector<tcp::Prioritizer::TestId> ids;
  ids.reserve(cycle.size());
  for (const auto& m : cycle) ids.push_back(model.id_of(m.test));
  return server::evaluate_cycle(cycle, ids, served, model, tcp::ChangeSet{});
}

using qprio::testing::merged;
using tcp::Verdict;

constexpr double kTolerance = 1e-12;

// Tests `names`, each taking a second and passing, except `failing`.
std::vector<tcp::MergedResult> cycle_of(const std::vector<std::string>& names,
                                        const std::vector<std::string>& failing) {
  std::vector<tcp::MergedResult> cycle;
  for (const auto& name : names) {
    const bool fails = std::find(failing.begin(), failing.end(), name) != failing.end();
    cycle.push_back(merged(name, fails ? Verdict::failed : Verdict::passed));
  }
  return cycle;
}

std::vector<tcp::Prioritizer::TestId> ids_of(const tcp::Prioritizer& model,
                                             const std::vector<tcp::MergedResult>& cycle) {
  std::vector<tcp::Prioritizer::TestId> ids;
  for (const auto& m : cycle) ids.push_back(model.id_of(m.test));
  return ids;
}

const std::vector<std::string> kFive = {"a", "b", "c", "d", "e"};

// A model that has seen a..e for three cycles in which only e failed: its order, and the baseline's,
// put e first, and the other four (equal histories) after it.
tcp::Prioritizer model_where_e_failed() {
  tcp::Prioritizer model;
  for (int k = 0; k < 3; ++k) model.learn(cycle_of(kFive, {"e"}));
  return model;
}

store::ServedOrder served(std::vector<std::string> order) {
  store::ServedOrder s;
  s.order = std::move(order);
  return s;
}

// The position (1-based) of a cycle's only failure among n tests of a second each gives APFD
// 1 - position / n + 1 / (2n).
double apfd_at(double position, double n) { return 1.0 - position / n + 1.0 / (2.0 * n); }

TEST(CycleEvaluation, TheExecutedOrderIsScoredRatherThanTheServedOne) {
  const tcp::Prioritizer model = model_where_e_failed();
  const auto cycle = cycle_of(kFive, {"e"});
  const std::vector<std::string> executed = {"a", "b", "c", "d", "e"};
  const auto e = evaluate_cycle(cycle, ids_of(model, cycle), served({"e", "a", "b", "c", "d"}), model, {}, executed);
  EXPECT_EQ(e.source, store::EvaluationSource::executed);
  ASSERT_TRUE(e.apfd && e.first_failure_seconds);
  EXPECT_NEAR(*e.apfd, apfd_at(5, 5), kTolerance);
  EXPECT_NEAR(*e.first_failure_seconds, 5.0, kTolerance);

  // The same cycle without an executed order is scored in the served order.
  const auto s = evaluate_cycle(cycle, ids_of(model, cycle), served({"e", "a", "b", "c", "d"}), model);
  EXPECT_EQ(s.source, store::EvaluationSource::served);
  ASSERT_TRUE(s.apfd);
  EXPECT_NEAR(*s.apfd, apfd_at(1, 5), kTolerance);
}

TEST(CycleEvaluation, APartialExecutedOrderIsFollowedByTheServedOrderThenByTheModelsOrder) {
  const tcp::Prioritizer model = model_where_e_failed();
  const auto cycle = cycle_of(kFive, {"e"});
  const auto ids = ids_of(model, cycle);
  // The model puts e before d (e failed), unlike the names: the rest's order is the model's.
  const std::vector<std::string> rest = {"d", "e"};
  ASSERT_EQ(model.rank(rest), (std::vector<std::size_t>{1, 0}));
  // b ran first, then the served c and a, then e and d in the model's order: e is fourth.
  const std::vector<std::string> executed = {"b"};
  const auto e = evaluate_cycle(cycle, ids, served({"c", "a"}), model, {}, executed);
  EXPECT_EQ(e.source, store::EvaluationSource::executed);
  ASSERT_TRUE(e.apfd && e.first_failure_seconds);
  EXPECT_NEAR(*e.apfd, apfd_at(4, 5), kTolerance);
  EXPECT_NEAR(*e.first_failure_seconds, 4.0, kTolerance);
  // Served alone: c, a, then e, d, b in the model's order; e is third.
  const auto s = evaluate_cycle(cycle, ids, served({"c", "a"}), model);
  EXPECT_EQ(s.source, store::EvaluationSource::served);
  EXPECT_NEAR(*s.apfd, apfd_at(3, 5), kTolerance);
  // Executed alone (no served order): b, then the model's order, e first of it.
  const auto x = evaluate_cycle(cycle, ids, std::nullopt, model, {}, executed);
  EXPECT_EQ(x.source, store::EvaluationSource::executed);
  EXPECT_NEAR(*x.apfd, apfd_at(2, 5), kTolerance);
}

TEST(CycleEvaluation, WithoutAnExecutedOrServedOrderTheModelsOwnOrderIsScored) {
  const tcp::Prioritizer model = model_where_e_failed();
  const auto cycle = cycle_of(kFive, {"e"});
  const auto e = evaluate_cycle(cycle, std::nullopt, model);
  EXPECT_EQ(e.source, store::EvaluationSource::model);
  ASSERT_TRUE(e.apfd && e.first_failure_seconds && e.detection);
  EXPECT_NEAR(*e.apfd, apfd_at(1, 5), kTolerance);
  EXPECT_NEAR(*e.first_failure_seconds, 1.0, kTolerance);
  EXPECT_EQ(e.detection->qprio.size(), 1u);
  EXPECT_NEAR(e.detection->qprio.at(0), 0.2, kTolerance);
}

TEST(CycleEvaluation, DetectionPointsAreTheShareOfTestTimeSpentAtEachFailureInEachOrder) {
  const tcp::Prioritizer model = model_where_e_failed();
  // a..e take 5..1 s (15 s); b and e fail. Run in name order.
  std::vector<tcp::MergedResult> cycle;
  for (std::size_t i = 0; i < kFive.size(); ++i)
    cycle.push_back(merged(kFive[i], kFive[i] == "b" || kFive[i] == "e" ? Verdict::failed : Verdict::passed,
                           static_cast<double>(kFive.size() - i)));
  const auto e = evaluate_cycle(cycle, ids_of(model, cycle), std::nullopt, model, {}, kFive);
  ASSERT_TRUE(e.detection);
  EXPECT_NEAR(e.detection->cycle_seconds, 15.0, kTolerance);
  // Executed: b after 5 + 4 s, e at the end.
  ASSERT_EQ(e.detection->qprio.size(), 2u);
  EXPECT_NEAR(e.detection->qprio[0], 9.0 / 15, kTolerance);
  EXPECT_NEAR(e.detection->qprio[1], 1.0, kTolerance);
  EXPECT_NEAR(*e.first_failure_seconds, 9.0, kTolerance);
  // The baseline (latest_failure) runs e first (it failed last time), then a, b, ... (equal histories,
  // by name): e after 1 s, b after 1 + 5 + 4 s.
  ASSERT_TRUE(e.baseline);
  EXPECT_EQ(e.baseline->name, kShadowBaseline);
  ASSERT_EQ(e.detection->baseline.size(), 2u);
  EXPECT_NEAR(e.detection->baseline[0], 1.0 / 15, kTolerance);
  EXPECT_NEAR(e.detection->baseline[1], 10.0 / 15, kTolerance);
  EXPECT_NEAR(*e.baseline->scores.first_failure_seconds, 1.0, kTolerance);
  // The optimal order: the failing tests first, shortest first: e after 1 s, b after 1 + 4 s.
  ASSERT_EQ(e.detection->optimal.size(), 2u);
  EXPECT_NEAR(e.detection->optimal[0], 1.0 / 15, kTolerance);
  EXPECT_NEAR(e.detection->optimal[1], 5.0 / 15, kTolerance);
}

TEST(CycleEvaluation, TheBaselineIsTheLatestFailureOrderOfTheHistoryBeforeTheCycle) {
  const tcp::Prioritizer model = model_where_e_failed();
  const auto cycle = cycle_of(kFive, {"e"});
  // The job ran e last; the rule, reading the history the model had, runs it first.
  const auto e = evaluate_cycle(cycle, ids_of(model, cycle), std::nullopt, model, {}, kFive);
  ASSERT_TRUE(e.baseline && e.baseline->scores.apfd && e.apfd);
  EXPECT_NEAR(*e.apfd, apfd_at(5, 5), kTolerance);
  EXPECT_NEAR(*e.baseline->scores.apfd, apfd_at(1, 5), kTolerance);
  ASSERT_EQ(tcp::latest_failure_order(kFive, model).front(), 4u);
  // With no history at all the rule's order is the names': e last.
  const tcp::Prioritizer fresh;
  const auto cold = evaluate_cycle(cycle, std::nullopt, fresh);
  ASSERT_TRUE(cold.baseline && cold.baseline->scores.apfd);
  EXPECT_NEAR(*cold.baseline->scores.apfd, apfd_at(5, 5), kTolerance);
}

TEST(CycleEvaluation, TestsThatTookNoTimeCountPositionsInsteadOfSeconds) {
  const tcp::Prioritizer model;
  std::vector<tcp::MergedResult> cycle;
  for (const char* name : {"a", "b", "c", "d"}) cycle.push_back(merged(name, Verdict::passed, 0.0));
  cycle[2].verdict = Verdict::failed;
  const std::vector<std::string> executed = {"a", "b", "c", "d"};
  const auto e = evaluate_cycle(cycle, ids_of(model, cycle), std::nullopt, model, {}, executed);
  ASSERT_TRUE(e.detection);
  EXPECT_EQ(e.detection->cycle_seconds, 0.0);
  ASSERT_EQ(e.detection->qprio.size(), 1u);
  EXPECT_NEAR(e.detection->qprio[0], 3.0 / 4, kTolerance);
  ASSERT_EQ(e.detection->optimal.size(), 1u);
  EXPECT_NEAR(e.detection->optimal[0], 1.0 / 4, kTolerance);
}

TEST(CycleEvaluation, ACycleWithoutFailuresHasNoFailureScoresAndNoDetectionPoints) {
  const tcp::Prioritizer model = model_where_e_failed();
  const auto cycle = cycle_of(kFive, {});
  const auto e = evaluate_cycle(cycle, std::nullopt, model);
  EXPECT_FALSE(e.apfd);
  EXPECT_FALSE(e.apfdc);
  EXPECT_FALSE(e.first_failure_seconds);
  EXPECT_TRUE(e.nrpa);  // the order is still compared with the ideal one
  ASSERT_TRUE(e.baseline);
  EXPECT_FALSE(e.baseline->scores.apfd);
  EXPECT_FALSE(e.baseline->scores.first_failure_seconds);
  ASSERT_TRUE(e.detection);
  EXPECT_NEAR(e.detection->cycle_seconds, 5.0, kTolerance);
  EXPECT_TRUE(e.detection->qprio.empty());
  EXPECT_TRUE(e.detection->baseline.empty());
  EXPECT_TRUE(e.detection->optimal.empty());
  EXPECT_TRUE(e.detection->ran_everything);
}

TEST(CycleEvaluation, SkippedTestsAreNeitherRankedNorScoredWhereverAnOrderPutsThem) {
  const tcp::Prioritizer model = model_where_e_failed();
  auto cycle = cycle_of(kFive, {"c"});
  cycle.insert(cycle.begin(), merged("skipped", Verdict::skipped, 30.0));
  const std::vector<std::string> executed = {"skipped", "a", "b", "c"};
  const auto e = evaluate_cycle(cycle, ids_of(model, cycle), served({"skipped", "a"}), model, {}, executed);
  ASSERT_TRUE(e.apfd && e.detection);
  EXPECT_NEAR(*e.apfd, apfd_at(3, 5), kTolerance);  // c third of five, not fourth of six
  EXPECT_NEAR(e.detection->cycle_seconds, 5.0, kTolerance);  // without the skipped test's 30 s
  EXPECT_NEAR(e.detection->qprio.at(0), 3.0 / 5, kTolerance);
}

TEST(CycleEvaluation, ACycleLackingATestOfItsServedOrderDidNotRunEverything) {
  const tcp::Prioritizer model = model_where_e_failed();
  auto cycle = cycle_of(kFive, {"e"});
  cycle.push_back(merged("skipped", Verdict::skipped));
  const auto ids = ids_of(model, cycle);
  // A served test the cycle has no result for: a subset ran, and the order is scored without it.
  const auto subset = evaluate_cycle(cycle, ids, served({"e", "gone", "a"}), model);
  ASSERT_TRUE(subset.detection && subset.apfd);
  EXPECT_FALSE(subset.detection->ran_everything);
  EXPECT_NEAR(*subset.apfd, apfd_at(1, 5), kTolerance);
  // A skipped result counts as run; so does every cycle that had no served order.
  const auto with_skipped = served({"e", "skipped", "a", "b", "c", "d"});
  EXPECT_TRUE(evaluate_cycle(cycle, ids, with_skipped, model).detection->ran_everything);
  EXPECT_TRUE(evaluate_cycle(cycle, ids, std::nullopt, model).detection->ran_everything);
  const std::vector<std::string> executed = {"a"};
  EXPECT_TRUE(evaluate_cycle(cycle, ids, std::nullopt, model, {}, executed).detection->ran_everything);
}

TEST(CycleEvaluation, TestsTheModelHasNeverSeenAreRankedAndScoredWithTheOthers) {
  const tcp::Prioritizer model = model_where_e_failed();
  auto cycle = cycle_of(kFive, {});
  cycle.push_back(merged("new", Verdict::failed, 2.0));
  const auto ids = ids_of(model, cycle);
  ASSERT_EQ(ids.back(), tcp::Prioritizer::kUnknownTest);
  const auto e = evaluate_cycle(cycle, ids, std::nullopt, model);
  ASSERT_TRUE(e.apfd && e.detection);
  EXPECT_NEAR(e.detection->cycle_seconds, 7.0, kTolerance);
  EXPECT_EQ(e.detection->qprio.size(), 1u);
  EXPECT_EQ(e.detection->baseline.size(), 1u);
  // The overload that looks the names up itself agrees.
  const auto looked_up = evaluate_cycle(cycle, std::nullopt, model);
  ASSERT_TRUE(looked_up.apfd);
  EXPECT_DOUBLE_EQ(*looked_up.apfd, *e.apfd);
  // A model that has seen nothing scores a cycle all the same.
  const tcp::Prioritizer fresh;
  const auto cold = evaluate_cycle(cycle, std::nullopt, fresh);
  EXPECT_EQ(cold.source, store::EvaluationSource::model);
  EXPECT_TRUE(cold.apfd && cold.apfdc && cold.nrpa && cold.baseline && cold.detection);
}

// Two tests fail in turns, each in the cycle that changed its own source file, among fillers that never
// fail: after a few such cycles the change, not the history, tells which of the two runs first.
const std::string kAlpha = "tests/test_alpha.py::test_one";
const std::string kBeta = "tests/test_beta.py::test_two";
std::vector<std::string> alternating_suite() {
  std::vector<std::string> tests = {kAlpha, kBeta};
  for (int i = 0; i < 8; ++i) tests.push_back("tests/test_filler" + std::to_string(i) + ".py::test_f");
  return tests;
}
tcp::ChangeSet change_of_turn(int k) {
  return tcp::ChangeSet(std::vector<std::string>{k % 2 == 0 ? "src/alpha.py" : "src/beta.py", "README.md"});
}
const std::string& failing_in_turn(int k) { return k % 2 == 0 ? kAlpha : kBeta; }

// Twelve turns learned: beta failed last, so the history alone puts beta first.
tcp::Prioritizer model_of_alternating_turns() {
  tcp::Prioritizer model;
  for (int k = 0; k < 12; ++k) model.learn(cycle_of(alternating_suite(), {failing_in_turn(k)}), change_of_turn(k));
  return model;
}

void expect_same_evaluation(const store::Evaluation& a, const store::Evaluation& b) {
  EXPECT_EQ(a.source, b.source);
  EXPECT_EQ(a.apfd, b.apfd);
  EXPECT_EQ(a.apfdc, b.apfdc);
  EXPECT_EQ(a.nrpa, b.nrpa);
  EXPECT_EQ(a.first_failure_seconds, b.first_failure_seconds);
  EXPECT_EQ(a.change_moved_order, b.change_moved_order);
  ASSERT_EQ(a.baseline.has_value(), b.baseline.has_value());
  if (a.baseline) {
    EXPECT_EQ(a.baseline->name, b.baseline->name);
    EXPECT_EQ(a.baseline->scores.apfd, b.baseline->scores.apfd);
    EXPECT_EQ(a.baseline->scores.apfdc, b.baseline->scores.apfdc);
  }
  ASSERT_EQ(a.detection.has_value(), b.detection.has_value());
  if (a.detection) {
    EXPECT_EQ(a.detection->cycle_seconds, b.detection->cycle_seconds);
    EXPECT_EQ(a.detection->qprio, b.detection->qprio);
    EXPECT_EQ(a.detection->baseline, b.detection->baseline);
    EXPECT_EQ(a.detection->optimal, b.detection->optimal);
    EXPECT_EQ(a.detection->ran_everything, b.detection->ran_everything);
  }
}

TEST(CycleEvaluationChange, WithoutAChangeNothingIsSaidOfWhetherOneMovedTheOrder) {
  const tcp::Prioritizer model = model_of_alternating_turns();
  const auto cycle = cycle_of(alternating_suite(), {kAlpha});
  EXPECT_FALSE(evaluate_cycle(cycle, std::nullopt, model).change_moved_order.has_value());
  EXPECT_FALSE(evaluate_cycle(cycle, ids_of(model, cycle), std::nullopt, model, {}).change_moved_order.has_value());
}

TEST(CycleEvaluationChange, AChangeThatReordersTheModelsTestsMovedTheOrderAndIsScoredWithIt) {
  const tcp::Prioritizer model = model_of_alternating_turns();
  const auto cycle = cycle_of(alternating_suite(), {kAlpha});
  const auto ids = ids_of(model, cycle);
  const auto with = evaluate_cycle(cycle, ids, std::nullopt, model, change_of_turn(0));
  ASSERT_TRUE(with.change_moved_order.has_value());
  EXPECT_TRUE(*with.change_moved_order);
  ASSERT_TRUE(with.apfd);
  EXPECT_NEAR(*with.apfd, apfd_at(1, 10), kTolerance);  // alpha's own file changed: alpha first
  // Without the change the model follows the history: beta (failed last) first, alpha after it.
  const auto without = evaluate_cycle(cycle, ids, std::nullopt, model);
  ASSERT_TRUE(without.apfd);
  EXPECT_LT(*without.apfd, *with.apfd);
  // A change no test has anything to do with leaves the order where it was.
  const tcp::ChangeSet unrelated(std::vector<std::string>{"docs/unrelated.txt"});
  const auto moved = evaluate_cycle(cycle, ids, std::nullopt, model, unrelated).change_moved_order;
  ASSERT_TRUE(moved.has_value());
  EXPECT_FALSE(*moved);
}

TEST(CycleEvaluationChange, WithAServedOrderTheChangeIsJudgedOnTheModelsOwnOrder) {
  const tcp::Prioritizer model = model_of_alternating_turns();
  const auto suite = alternating_suite();
  const auto cycle = cycle_of(suite, {kAlpha});
  // The served order (perhaps an older model's) is scored as it is; whether the change moved the order
  // is asked of the current model's order of the same tests.
  const auto e = evaluate_cycle(cycle, ids_of(model, cycle), served(suite), model, change_of_turn(0));
  EXPECT_EQ(e.source, store::EvaluationSource::served);
  EXPECT_NEAR(*e.apfd, apfd_at(1, 10), kTolerance);
  ASSERT_TRUE(e.change_moved_order.has_value());
  EXPECT_TRUE(*e.change_moved_order);
}

TEST(CycleEvaluationChange, TheTestsAnOrderLeftOutAreRankedWithTheChange) {
  const tcp::Prioritizer model = model_of_alternating_turns();
  const auto cycle = cycle_of(alternating_suite(), {kAlpha});
  const auto ids = ids_of(model, cycle);
  const std::vector<std::string> executed = {"tests/test_filler0.py::test_f"};
  // After the one executed filler, the rest in the model's order with the change: alpha second.
  const auto with = evaluate_cycle(cycle, ids, std::nullopt, model, change_of_turn(0), executed);
  ASSERT_TRUE(with.apfd);
  EXPECT_NEAR(*with.apfd, apfd_at(2, 10), kTolerance);
  // Without it, beta (failed last) comes before alpha.
  const auto without = evaluate_cycle(cycle, ids, std::nullopt, model, {}, executed);
  ASSERT_TRUE(without.apfd);
  EXPECT_LT(*without.apfd, *with.apfd);
}

TEST(CycleEvaluationChange, SignalsReadByTheCallerGiveTheEvaluationThatReadingTheChangeHereGives) {
  const tcp::Prioritizer model = model_of_alternating_turns();
  // A skipped result first: the signals are the cycle's entries', the ranking the non-skipped tests'.
  auto cycle = cycle_of(alternating_suite(), {kAlpha});
  cycle.insert(cycle.begin(), merged("tests/test_gamma.py::test_skipped", Verdict::skipped));
  const auto ids = ids_of(model, cycle);
  const tcp::ChangeSet changes = change_of_turn(0);
  const auto signals = model.cycle_change_signals(cycle, ids, changes);
  ASSERT_EQ(signals.size(), cycle.size());
  const std::vector<std::string> executed = {"tests/test_filler3.py::test_f"};
  for (const auto& order : {std::optional<store::ServedOrder>{}, std::optional<store::ServedOrder>(served({kBeta}))}) {
    SCOPED_TRACE(order ? "served" : "model");
    const auto read_here = evaluate_cycle(cycle, ids, order, model, changes);
    ASSERT_TRUE(read_here.change_moved_order.has_value());
    EXPECT_TRUE(*read_here.change_moved_order);
    expect_same_evaluation(evaluate_cycle(cycle, ids, order, model, changes, {}, signals), read_here);
    expect_same_evaluation(evaluate_cycle(cycle, ids, order, model, changes, executed, signals),
                           evaluate_cycle(cycle, ids, order, model, changes, executed));
  }
}

}  // namespace
}  // namespace qprio::server
