// The mapping between core types and the store's rows: a ProjectModel rebuilt from a project's stored
// blobs (model, histories, change evidence checkpoint and the log after it) equals the prioritizer that
// committed them; a blob that cannot be decoded is a DecodeError, whichever it is; the model record and
// the history records a trained prioritizer commits; the hyperparameters echoed beside the model.
// A real SQLite file in a temporary directory, real prioritizers.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "core/tcp/agent_config.h"
#include "core/tcp/agent_model.h"
#include "core/tcp/byte_codec.h"
#include "core/tcp/change_evidence.h"
#include "core/tcp/change_set.h"
#include "core/tcp/test_history.h"
#include "core/tcp/prioritizer.h"
#include "server/service/model_mapping.h"
#include "server/service/project_model.h"
#include "server/store/sqlite/sqlite_store.h"
#include "tests/support/learned_project.h"
#include "tests/support/temp_dir.h"

namespace qprio::server {
namespace {

using qprio::testing::LearnedProject;
using qprio::testing::merged;
using tcp::Verdict;

store::StoreOptions fast_store() {
  store::StoreOptions options;
  options.synchronous = store::Synchronous::off;  // durability is the store tests' business
  return options;
}

// Learned in an order that is not the name order, so test ids and names disagree.
const std::vector<std::string> kTests = {"zeta", "alpha", "mu", "beta", "omega", "kappa"};

std::vector<tcp::MergedResult> cycle_failing(std::size_t failing) {
  std::vector<tcp::MergedResult> cycle;
  for (std::size_t i = 0; i < kTests.size(); ++i)
    cycle.push_back(merged(kTests[i], i == failing ? Verdict::failed : Verdict::passed,
                           0.5 + 0.25 * static_cast<double>(i), "tests/" + kTests[i] + "_test.py"));
  return cycle;
}

std::vector<std::string> change_for(std::size_t k) { return {"src/" + kTests[k % kTests.size()] + ".py", "README.md"}; }

class ModelMapping : public ::testing::Test {
 protected:
  ModelMapping() : store(dir.file("qprio.db"), fast_store()) {}

  qprio::testing::TempDir dir;
  store::SqliteStore store;
};

void expect_same_prioritizer(const tcp::Prioritizer& rebuilt, const tcp::Prioritizer& committed) {
  EXPECT_TRUE(rebuilt.model() == committed.model());
  EXPECT_EQ(rebuilt.cycles_seen(), committed.cycles_seen());
  EXPECT_EQ(rebuilt.histories(), committed.histories());
  EXPECT_TRUE(rebuilt.change_evidence() == committed.change_evidence());
  for (const auto& test : kTests) {
    EXPECT_EQ(rebuilt.id_of(test), committed.id_of(test)) << test;
    ASSERT_NE(rebuilt.history(test), nullptr) << test;
    EXPECT_TRUE(*rebuilt.history(test) == *committed.history(test)) << test;
  }
  EXPECT_EQ(rebuilt.rank(kTests), committed.rank(kTests));
  const tcp::ChangeSet changes(change_for(2));
  EXPECT_EQ(rebuilt.rank(kTests, rebuilt.histories_of(kTests), changes),
            committed.rank(kTests, committed.histories_of(kTests), changes));
}

TEST_F(ModelMapping, AProjectWithoutAModelIsAnUntrainedPrioritizerAtVersionZero) {
  const ProjectModel model = project_model_from(store::ProjectState{});
  EXPECT_EQ(model.version, 0u);
  EXPECT_EQ(model.evidence_pending, 0u);
  EXPECT_EQ(model.prioritizer.cycles_seen(), 0u);
  EXPECT_EQ(model.prioritizer.histories(), 0u);
  EXPECT_TRUE(model.prioritizer.change_evidence().empty());
  EXPECT_TRUE(model.prioritizer.model() == tcp::AgentModel::fresh(tcp::AgentConfig{}));
}

TEST_F(ModelMapping, AModelRebuiltFromItsBlobsEqualsTheOneCommitted) {
  // Checkpoints of the evidence after cycles 4 and 8; the two cycles after the last one are its log.
  LearnedProject project(store, "p", 4);
  for (std::size_t k = 0; k < 10; ++k) project.commit(cycle_failing(k % kTests.size()), change_for(k));
  ASSERT_EQ(project.evidence_pending(), 2u);
  auto state = store.load_project_state("p");
  ASSERT_TRUE(state && state->model);
  ASSERT_EQ(state->change_log.size(), 2u);
  const ProjectModel rebuilt = project_model_from(std::move(*state));
  EXPECT_EQ(rebuilt.version, 10u);
  EXPECT_EQ(rebuilt.evidence_pending, 2u);
  expect_same_prioritizer(rebuilt.prioritizer, project.prioritizer());
}

TEST_F(ModelMapping, AModelWithoutChangesRebuildsWithoutEvidence) {
  LearnedProject project(store, "p");
  for (std::size_t k = 0; k < 5; ++k) project.commit(cycle_failing(k));
  const ProjectModel rebuilt = project_model_from(*store.load_project_state("p"));
  EXPECT_EQ(rebuilt.version, 5u);
  EXPECT_EQ(rebuilt.evidence_pending, 0u);
  EXPECT_TRUE(rebuilt.prioritizer.change_evidence().empty());
  expect_same_prioritizer(rebuilt.prioritizer, project.prioritizer());
}

TEST_F(ModelMapping, AModelBlobThatCannotBeDecodedIsADecodeError) {
  LearnedProject project(store, "p");
  for (std::size_t k = 0; k < 3; ++k) project.commit(cycle_failing(k));
  const store::ProjectState good = *store.load_project_state("p");
  ASSERT_NO_THROW(project_model_from(good));

  store::ProjectState truncated = good;
  truncated.model->model_blob.pop_back();
  EXPECT_THROW(project_model_from(truncated), tcp::DecodeError);
  store::ProjectState flipped = good;
  flipped.model->model_blob[flipped.model->model_blob.size() / 2] ^= 0x40;
  EXPECT_THROW(project_model_from(flipped), tcp::DecodeError);
  store::ProjectState other_kind = good;  // a history's bytes where the model's belong
  other_kind.model->model_blob = good.histories.front().history;
  EXPECT_THROW(project_model_from(other_kind), tcp::DecodeError);
}

TEST_F(ModelMapping, AHistoryBlobThatCannotBeDecodedIsADecodeError) {
  LearnedProject project(store, "p");
  for (std::size_t k = 0; k < 3; ++k) project.commit(cycle_failing(k));
  store::ProjectState state = *store.load_project_state("p");
  state.histories.back().history.resize(state.histories.back().history.size() / 2);
  EXPECT_THROW(project_model_from(std::move(state)), tcp::DecodeError);
}

TEST_F(ModelMapping, AChangeEvidenceBlobThatCannotBeDecodedIsADecodeError) {
  LearnedProject project(store, "p", 1);  // a checkpoint with every cycle
  for (std::size_t k = 0; k < 3; ++k) project.commit(cycle_failing(k), change_for(k));
  store::ProjectState state = *store.load_project_state("p");
  ASSERT_FALSE(state.model->change_evidence.empty());
  ASSERT_NO_THROW(project_model_from(state));
  state.model->change_evidence.pop_back();
  EXPECT_THROW(project_model_from(std::move(state)), tcp::DecodeError);
}

TEST(ModelRecord, HoldsTheModelBlobItsVersionWhatItHasSeenAndTheHyperparameters) {
  tcp::Prioritizer prioritizer;
  for (std::size_t k = 0; k < 4; ++k) prioritizer.learn(cycle_failing(k));
  const store::ModelRecord record = model_record(prioritizer, 7);
  EXPECT_EQ(record.version, 7u);
  EXPECT_EQ(record.cycles_seen, 4u);
  EXPECT_TRUE(tcp::AgentModel::from_bytes(record.model_blob) == prioritizer.model());
  EXPECT_EQ(record.hyperparameters, hyperparameters_text(prioritizer.config()));
  EXPECT_TRUE(record.change_evidence.empty());  // nothing learned from changes: no evidence to store
}

TEST(ModelRecord, CarriesTheChangeEvidenceUnlessToldToLeaveItOut) {
  tcp::Prioritizer prioritizer;
  for (std::size_t k = 0; k < 4; ++k) prioritizer.learn(cycle_failing(k), tcp::ChangeSet(change_for(k)));
  ASSERT_FALSE(prioritizer.change_evidence().empty());
  const store::ModelRecord with = model_record(prioritizer, 4);
  ASSERT_FALSE(with.change_evidence.empty());
  EXPECT_TRUE(tcp::ChangeEvidence::from_bytes(with.change_evidence) == prioritizer.change_evidence());
  const store::ModelRecord without = model_record(prioritizer, 4, false);
  EXPECT_TRUE(without.change_evidence.empty());
  EXPECT_EQ(without.model_blob, with.model_blob);
}

TEST(HistoryRecords, HoldEachTestsHistoryIdRunsLastVerdictAndExpectedDuration) {
  tcp::Prioritizer prioritizer;
  prioritizer.learn(cycle_failing(0));
  const auto cycle = cycle_failing(1);
  prioritizer.learn(cycle);
  const auto records = history_records(prioritizer, cycle);
  ASSERT_EQ(records.size(), cycle.size());
  for (std::size_t k = 0; k < cycle.size(); ++k) {
    const store::TestHistoryRecord& r = records[k];
    SCOPED_TRACE(r.test);
    EXPECT_EQ(r.test, cycle[k].test);  // in the cycle's order
    const tcp::TestHistory* h = prioritizer.history(r.test);
    ASSERT_NE(h, nullptr);
    EXPECT_TRUE(tcp::TestHistory::from_bytes(r.history) == *h);
    EXPECT_EQ(r.model_id, prioritizer.id_of(r.test));
    EXPECT_EQ(r.runs, 2u);
    EXPECT_EQ(r.last_verdict, k == 1 ? Verdict::failed : Verdict::passed);
    EXPECT_DOUBLE_EQ(r.expected_duration, prioritizer.expected_duration(h));
  }
  EXPECT_EQ(records[0].model_id, 0u);  // ids in the order tests were first learned, not by name
  EXPECT_EQ(records[1].model_id, 1u);
}

TEST(HistoryRecords, ATestRecordedOnlyAsSkippedHasTheSkippedVerdictAndNoRuns) {
  tcp::Prioritizer prioritizer;
  std::vector<tcp::MergedResult> cycle = {merged("runs", Verdict::failed), merged("never_runs", Verdict::skipped)};
  prioritizer.learn(cycle);
  cycle[0].verdict = Verdict::skipped;  // skipped now, but its history knows its last run failed
  prioritizer.learn(cycle);
  const auto records = history_records(prioritizer, cycle);
  ASSERT_EQ(records.size(), 2u);
  EXPECT_EQ(records[0].last_verdict, Verdict::failed);
  EXPECT_EQ(records[0].runs, 1u);
  EXPECT_EQ(records[1].last_verdict, Verdict::skipped);
  EXPECT_EQ(records[1].runs, 0u);
}

TEST(HistoryRecords, ATestThePrioritizerHasNotLearnedGetsAnEmptyHistoryAndTheColdStartDuration) {
  tcp::Prioritizer prioritizer;
  prioritizer.learn(cycle_failing(0));
  const std::vector<tcp::MergedResult> unlearned = {merged("unknown", Verdict::passed, 9.0)};
  const auto records = history_records(prioritizer, unlearned);
  ASSERT_EQ(records.size(), 1u);
  EXPECT_EQ(records[0].history, tcp::TestHistory{}.to_bytes());
  EXPECT_EQ(records[0].runs, 0u);
  EXPECT_EQ(records[0].model_id, 0u);
  EXPECT_FALSE(records[0].last_verdict.has_value());
  EXPECT_DOUBLE_EQ(records[0].expected_duration, prioritizer.expected_duration(nullptr));
}

TEST(Hyperparameters, EchoTheConfigsValues) {
  tcp::AgentConfig config;
  config.seed = 42;
  config.min_failing_cycles = 5;
  config.evidence_z = 1.5;
  const auto json = nlohmann::json::parse(hyperparameters_text(config));
  EXPECT_EQ(json.at("seed"), 42);
  EXPECT_EQ(json.at("min_failing_cycles"), 5);
  EXPECT_EQ(json.at("evidence_z"), 1.5);
  EXPECT_NE(json, nlohmann::json::parse(hyperparameters_text(tcp::AgentConfig{})));
}

}  // namespace
}  // namespace qprio::server
