// One cycle = one transaction: failures mid-commit leave nothing behind; retries, conflicts,
// stale models and invalid values write nothing; deleting a project cascades everywhere.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <string>

#include "server/store/store.h"
#include "tests/support/store_fixture.h"

namespace qprio::store {
namespace {

using qprio::testing::make_cycle;
using qprio::testing::StoreContract;
using qprio::testing::stored_cycle;

const std::vector<std::string> kTables = {"projects", "tests", "cycles", "results", "test_histories", "models",
                                          "model_checkpoints", "served_orders", "evaluations"};

class StoreAtomicity : public qprio::testing::StoreContract {
 protected:
  void SetUp() override {
    StoreContract::SetUp();
    store_ = open();
    first_ = make_cycle("alpha", "c1", 20, 1);
    ASSERT_TRUE(store_->commit_cycle(first_).committed);
    before_ = row_counts(kTables);
  }

  void expect_unchanged() {
    EXPECT_EQ(row_counts(kTables), before_);
    const auto state = store_->load_project_state("alpha");
    ASSERT_TRUE(state && state->model);
    EXPECT_EQ(state->model->version, 1u);
    EXPECT_EQ(state->model->model_blob, first_.model.model_blob);
    EXPECT_EQ(state->last_seq, 1u);
    ASSERT_EQ(state->histories.size(), 20u);
    for (const auto& h : state->histories) EXPECT_EQ(h.last_seen_seq, 1u) << h.test;
    EXPECT_FALSE(stored_cycle(*store_, "alpha", "c2").has_value());
  }

  std::unique_ptr<Store> store_;
  NewCycle first_;
  std::map<std::string, std::int64_t> before_;
};

INSTANTIATE_STORE_CONTRACT(StoreAtomicity);

TEST_P(StoreAtomicity, FeatureUpsertFailureMidCommitWritesNothing) {
  // 30 tests: 10 new ones. The CHECK on expected_duration fails at the last feature, after the
  // cycle row, all results, the new tests and 29 feature upserts were written in the transaction.
  auto second = make_cycle("alpha", "c2", 30, 2);
  second.histories.back().expected_duration = -1.0;
  try {
    store_->commit_cycle(second);
    FAIL() << "a CHECK violation was committed";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::constraint);
    EXPECT_NE(std::string(e.what()).find("expected_duration"), std::string::npos) << e.what();
  }
  expect_unchanged();
}

TEST_P(StoreAtomicity, EvaluationFailureAfterModelWriteWritesNothing) {
  // The evaluation row is written last, after the model upsert.
  auto second = make_cycle("alpha", "c2", 20, 2);
  second.evaluation.apfd = 5.0;
  EXPECT_THROW(store_->commit_cycle(second), StoreError);
  expect_unchanged();
}

TEST_P(StoreAtomicity, DuplicateTestInOneCycleWritesNothing) {
  auto second = make_cycle("alpha", "c2", 20, 2);
  second.results.push_back(second.results.front());
  second.failures += 1;
  second.tests += 1;
  try {
    store_->commit_cycle(second);
    FAIL() << "two results for one test were committed";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::constraint);
  }
  expect_unchanged();
}

TEST_P(StoreAtomicity, FailedFirstCycleDoesNotCreateTheProject) {
  auto fresh = make_cycle("newproject", "c1", 5, 1);
  fresh.histories.front().expected_duration = -2.0;
  EXPECT_THROW(store_->commit_cycle(fresh), StoreError);
  EXPECT_FALSE(store_->project_exists("newproject"));
  expect_unchanged();
}

TEST_P(StoreAtomicity, WriterRecoversAfterAFailedCommit) {
  auto bad = make_cycle("alpha", "c2", 20, 2);
  bad.evaluation.nrpa = -3.0;
  EXPECT_THROW(store_->commit_cycle(bad), StoreError);
  const auto good = make_cycle("alpha", "c2", 20, 2);
  const auto outcome = store_->commit_cycle(good);
  EXPECT_TRUE(outcome.committed);
  EXPECT_EQ(outcome.cycle.seq, 2u);
  EXPECT_EQ(store_->load_project_state("alpha")->model->version, 2u);
}

TEST_P(StoreAtomicity, RetryWithSameContentReturnsStoredAnswerAndWritesNothing) {
  auto retry = make_cycle("alpha", "c1", 20, 2);  // a retry trained again: must not replace anything
  const auto outcome = store_->commit_cycle(retry);
  EXPECT_FALSE(outcome.committed);
  EXPECT_EQ(outcome.cycle.content_hash, first_.content_hash);
  EXPECT_EQ(outcome.cycle.model_version, 1u);
  EXPECT_EQ(outcome.cycle.seq, 1u);
  ASSERT_TRUE(outcome.cycle.evaluation.has_value());
  EXPECT_DOUBLE_EQ(*outcome.cycle.evaluation->apfd, 0.75);
  EXPECT_EQ(row_counts(kTables), before_);
  EXPECT_EQ(store_->load_project_state("alpha")->model->version, 1u);
}

TEST_P(StoreAtomicity, SameIdWithDifferentContentIsReportedNotWritten) {
  auto other = make_cycle("alpha", "c1", 3, 2);
  other.content_hash = "something-else";
  const auto outcome = store_->commit_cycle(other);
  EXPECT_FALSE(outcome.committed);
  EXPECT_NE(outcome.cycle.content_hash, other.content_hash);
  EXPECT_EQ(outcome.cycle.tests, 20u);
  expect_unchanged();
  const auto found = stored_cycle(*store_, "alpha", "c1");
  ASSERT_TRUE(found.has_value());
  EXPECT_EQ(found->content_hash, first_.content_hash);
}

TEST_P(StoreAtomicity, StaleBaseModelVersionIsAConflict) {
  auto second = make_cycle("alpha", "c2", 20, 2);
  second.base_model_version = 0;  // trained from an empty model, but version 1 is committed
  try {
    store_->commit_cycle(second);
    FAIL() << "a model trained from a stale version was committed";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::stale_version);
  }
  expect_unchanged();
  second.base_model_version = 1;
  EXPECT_TRUE(store_->commit_cycle(second).committed);
}

TEST_P(StoreAtomicity, NonFiniteValuesAreRefusedBeforeWriting) {
  auto nan_duration = make_cycle("alpha", "c2", 20, 2);
  nan_duration.results[3].duration = std::numeric_limits<double>::quiet_NaN();
  auto inf_expected = make_cycle("alpha", "c2", 20, 2);
  inf_expected.histories[4].expected_duration = std::numeric_limits<double>::infinity();
  auto nan_metric = make_cycle("alpha", "c2", 20, 2);
  nan_metric.evaluation.apfdc = std::nan("");
  auto inf_baseline = make_cycle("alpha", "c2", 20, 2);
  inf_baseline.evaluation.baseline = BaselineEvaluation{"latest_failure", {}};
  inf_baseline.evaluation.baseline->scores.first_failure_seconds = std::numeric_limits<double>::infinity();
  for (const auto* bad : {&nan_duration, &inf_expected, &nan_metric, &inf_baseline}) {
    try {
      store_->commit_cycle(*bad);
      ADD_FAILURE() << "a non-finite value was accepted";
    } catch (const StoreError& e) {
      EXPECT_EQ(e.kind(), StoreErrorKind::invalid_argument) << e.what();
    }
  }
  expect_unchanged();
}

TEST_P(StoreAtomicity, FailureCountMustMatchResults) {
  auto second = make_cycle("alpha", "c2", 20, 2);
  second.failures += 1;
  try {
    store_->commit_cycle(second);
    FAIL() << "an inconsistent failure count was accepted";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::invalid_argument);
  }
  expect_unchanged();
}

class StoreCascade : public qprio::testing::StoreContract {};
INSTANTIATE_STORE_CONTRACT(StoreCascade);

TEST_P(StoreCascade, DeletingAProjectRemovesEverythingOfItOnly) {
  const auto opened = open();
  Store& store = *opened;
  const auto empty = row_counts(kTables);
  store.commit_cycle(make_cycle("keep", "k1", 10, 1));
  store.save_served_order("keep", "k2", std::vector<std::string>{"a", "b"}, 1, {});
  const auto only_keep = row_counts(kTables);

  for (int k = 1; k <= 3; ++k) store.commit_cycle(make_cycle("drop", "d" + std::to_string(k), 15, static_cast<std::uint64_t>(k)));
  store.save_served_order("drop", "d4", std::vector<std::string>{"x"}, 3, {});
  EXPECT_NE(row_counts(kTables), only_keep);

  EXPECT_TRUE(store.delete_project("drop"));
  EXPECT_EQ(row_counts(kTables), only_keep);
  EXPECT_FALSE(store.project_exists("drop"));
  EXPECT_FALSE(stored_cycle(store, "drop", "d1").has_value());
  EXPECT_FALSE(store.find_served_order("drop", "d4").has_value());
  EXPECT_TRUE(stored_cycle(store, "keep", "k1").has_value());
  EXPECT_TRUE(store.find_served_order("keep", "k2").has_value());
  EXPECT_EQ(store.load_project_state("keep")->histories.size(), 10u);

  EXPECT_FALSE(store.delete_project("drop"));
  EXPECT_TRUE(store.delete_project("keep"));
  EXPECT_EQ(row_counts(kTables), empty);
}

TEST_P(StoreCascade, DeletedProjectCanStartOver) {
  const auto opened = open();
  Store& store = *opened;
  store.commit_cycle(make_cycle("p", "c1", 5, 1));
  store.delete_project("p");
  const auto outcome = store.commit_cycle(make_cycle("p", "c1", 5, 1));
  EXPECT_TRUE(outcome.committed);
  EXPECT_EQ(outcome.cycle.seq, 1u);
}

}  // namespace
}  // namespace qprio::store
