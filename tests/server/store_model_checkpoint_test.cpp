// The model as a checkpoint plus deltas (SQLite schema 12 / PostgreSQL 7), on both backends: a cycle
// with a model delta keeps the stored checkpoint and its delta comes back in the next load's model_log
// (oldest first, with its seq and model version); a cycle without one writes the checkpoint and clears
// the deltas it supersedes, and only those; a refused commit writes neither; a repair's
// replace_model_and_histories leaves an empty model_log; a models row without a checkpoint loads an
// empty blob (the repair path) and every cycle.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "server/store/store.h"
#include "tests/support/store_fixture.h"

namespace qprio::store {
namespace {

using qprio::testing::create_project;
using qprio::testing::make_cycle;
using qprio::testing::numbered;

class StoreModelCheckpoint : public qprio::testing::StoreContract {
 protected:
  void SetUp() override {
    StoreContract::SetUp();
    store_ = open();
  }

  // Cycle `k` of project "p" (model version k): a checkpoint cycle when `delta` is empty, else a cycle
  // carrying `delta`. Its model blob differs from every other cycle's, so a blob written by mistake shows.
  NewCycle cycle(std::uint64_t k, Blob delta = {}) const {
    NewCycle c = make_cycle("p", numbered("c", k), 6, k);
    c.model.model_blob = Blob(64 + k, static_cast<std::uint8_t>(0x80 + k));
    c.model.hyperparameters = numbered(R"({"cycle":)", k) + "}";
    c.model_delta = std::move(delta);
    return c;
  }
  void commit(const NewCycle& c) const { ASSERT_TRUE(store_->commit_cycle(c).committed) << c.client_id; }
  static Blob delta_of(std::uint64_t k) { return Blob(10 + k, static_cast<std::uint8_t>(k)); }

  std::int64_t stored_deltas() const { return query_int("SELECT count(*) FROM cycles WHERE model_delta IS NOT NULL"); }
  std::int64_t checkpoint_rows() const { return query_int("SELECT count(*) FROM model_checkpoints"); }

  // The loaded model's checkpoint is cycle `k`'s model, as of seq k.
  static void expect_checkpoint(const ModelRecord& model, const NewCycle& k) {
    EXPECT_EQ(model.model_blob, k.model.model_blob);
    EXPECT_EQ(model.checkpoint_version, k.model.version);
    EXPECT_EQ(model.checkpoint_seq, k.model.version);  // cycle k is the project's k-th
  }
  // model_log holds exactly the delta cycles `ks` in this order, each with its version and delta.
  static void expect_log(const std::vector<ModelDeltaEntry>& log, const std::vector<std::uint64_t>& ks) {
    ASSERT_EQ(log.size(), ks.size());
    for (std::size_t i = 0; i < ks.size(); ++i) {
      EXPECT_EQ(log[i].seq, ks[i]) << i;
      EXPECT_EQ(log[i].model_version, ks[i]) << i;
      EXPECT_EQ(log[i].delta, delta_of(ks[i])) << i;
    }
  }

  std::unique_ptr<Store> store_;
};

INSTANTIATE_STORE_CONTRACT(StoreModelCheckpoint);

TEST_P(StoreModelCheckpoint, ADeltaCycleKeepsTheCheckpointAndItsDeltaComesBackInTheModelLog) {
  const NewCycle first = cycle(1);
  commit(first);
  NewCycle second = cycle(2, delta_of(2));
  second.base_model_version = 1;
  commit(second);

  const auto state = store_->load_project_state("p");
  ASSERT_TRUE(state && state->model);
  // The models row is the current one; the checkpoint is still cycle 1's, whose blob was not rewritten.
  EXPECT_EQ(state->model->version, 2u);
  EXPECT_EQ(state->model->cycles_seen, 2u);
  EXPECT_EQ(state->model->hyperparameters, second.model.hyperparameters);
  expect_checkpoint(*state->model, first);
  expect_log(state->model_log, {2});
  EXPECT_EQ(state->last_seq, 2u);
  EXPECT_EQ(store_->model_version("p"), 2u);
  EXPECT_EQ(checkpoint_rows(), 1);
  EXPECT_EQ(stored_deltas(), 1);
  EXPECT_EQ(query_int("SELECT seq FROM model_checkpoints"), 1);
  EXPECT_EQ(query_int("SELECT version FROM model_checkpoints"), 1);
}

TEST_P(StoreModelCheckpoint, DeltasComeBackOldestFirstAndACheckpointCycleSupersedesThem) {
  commit(cycle(1));
  for (std::uint64_t k = 2; k <= 5; ++k) commit(cycle(k, delta_of(k)));
  {
    const auto state = store_->load_project_state("p");
    ASSERT_TRUE(state && state->model);
    EXPECT_EQ(state->model->version, 5u);
    expect_checkpoint(*state->model, cycle(1));
    expect_log(state->model_log, {2, 3, 4, 5});
  }
  EXPECT_EQ(stored_deltas(), 4);

  const NewCycle sixth = cycle(6);
  commit(sixth);
  {
    const auto state = store_->load_project_state("p");
    ASSERT_TRUE(state && state->model);
    EXPECT_EQ(state->model->version, 6u);
    expect_checkpoint(*state->model, sixth);
    EXPECT_TRUE(state->model_log.empty());
  }
  EXPECT_EQ(stored_deltas(), 0);  // superseded: NULL in the checkpoint's transaction
  EXPECT_EQ(checkpoint_rows(), 1);

  // The deltas after the new checkpoint come back alone.
  commit(cycle(7, delta_of(7)));
  const auto state = store_->load_project_state("p");
  ASSERT_TRUE(state && state->model);
  expect_checkpoint(*state->model, sixth);
  expect_log(state->model_log, {7});
}

TEST_P(StoreModelCheckpoint, ACheckpointClearsOnlyTheDeltasAfterThePreviousCheckpoint) {
  commit(cycle(1));
  commit(cycle(2, delta_of(2)));
  commit(cycle(3));
  commit(cycle(4, delta_of(4)));
  // A delta left on a cycle before the checkpoint (the store never leaves one): the next checkpoint's
  // clearing is the range after the previous checkpoint, so it stays.
  exec_sql("UPDATE cycles SET model_delta = (SELECT model_blob FROM model_checkpoints) WHERE seq = 1");
  EXPECT_EQ(stored_deltas(), 2);
  commit(cycle(5));
  EXPECT_EQ(stored_deltas(), 1);
  EXPECT_EQ(query_int("SELECT seq FROM cycles WHERE model_delta IS NOT NULL"), 1);
  const auto state = store_->load_project_state("p");
  ASSERT_TRUE(state && state->model);
  expect_checkpoint(*state->model, cycle(5));
  EXPECT_TRUE(state->model_log.empty());
}

TEST_P(StoreModelCheckpoint, ARefusedCommitWritesNeitherACheckpointNorADelta) {
  const NewCycle first = cycle(1);
  commit(first);
  const NewCycle second = cycle(2, delta_of(2));
  commit(second);
  const auto expect_unchanged = [&](const char* what) {
    SCOPED_TRACE(what);
    const auto state = store_->load_project_state("p");
    ASSERT_TRUE(state && state->model);
    EXPECT_EQ(state->model->version, 2u);
    EXPECT_EQ(state->model->hyperparameters, second.model.hyperparameters);
    expect_checkpoint(*state->model, first);
    expect_log(state->model_log, {2});
    EXPECT_EQ(state->last_seq, 2u);
    EXPECT_EQ(checkpoint_rows(), 1);
    EXPECT_EQ(stored_deltas(), 1);
  };

  // Trained from a model that is no longer the committed one, as a checkpoint and as a delta.
  for (const bool with_delta : {false, true}) {
    NewCycle stale = cycle(3, with_delta ? delta_of(3) : Blob{});
    stale.base_model_version = 1;
    try {
      store_->commit_cycle(stale);
      ADD_FAILURE() << "a commit trained from a stale model was written";
    } catch (const StoreError& e) {
      EXPECT_EQ(e.kind(), StoreErrorKind::stale_version) << e.what();
    }
    expect_unchanged(with_delta ? "stale delta" : "stale checkpoint");
  }
  // A retry of a stored cycle, and another content under a stored id, with a checkpoint (which would
  // clear cycle 2's delta) and with a delta.
  for (const bool with_delta : {false, true}) {
    for (const bool same_content : {true, false}) {
      NewCycle again = cycle(3, with_delta ? delta_of(3) : Blob{});
      again.client_id = numbered("c", 2);
      if (same_content) again.content_hash = second.content_hash;
      const CommitOutcome outcome = store_->commit_cycle(again);
      EXPECT_FALSE(outcome.committed);
      EXPECT_EQ(outcome.cycle.seq, 2u);
      expect_unchanged(same_content ? "retry" : "conflict");
    }
  }
}

TEST_P(StoreModelCheckpoint, ReplaceModelAndHistoriesWritesTheCheckpointAsOfTheNewestCycle) {
  commit(cycle(1));
  commit(cycle(2, delta_of(2)));
  commit(cycle(3, delta_of(3)));
  auto state = store_->load_project_state("p");
  ASSERT_TRUE(state && state->model);
  ASSERT_EQ(state->model_log.size(), 2u);

  ModelRecord rebuilt = cycle(4).model;  // a repair writes the next version
  ASSERT_TRUE(store_->replace_model_and_histories("p", 3, rebuilt, state->histories));
  state = store_->load_project_state("p");
  ASSERT_TRUE(state && state->model);
  EXPECT_EQ(state->model->version, 4u);
  EXPECT_EQ(state->model->model_blob, rebuilt.model_blob);
  EXPECT_EQ(state->model->checkpoint_version, 4u);
  EXPECT_EQ(state->model->checkpoint_seq, 3u);  // the newest cycle's
  EXPECT_TRUE(state->model_log.empty());
  EXPECT_EQ(stored_deltas(), 0);

  // The next delta cycle is read onto the repaired checkpoint.
  NewCycle next = cycle(5, delta_of(4));
  next.base_model_version = 4;
  commit(next);
  state = store_->load_project_state("p");
  ASSERT_TRUE(state && state->model);
  EXPECT_EQ(state->model->checkpoint_seq, 3u);
  ASSERT_EQ(state->model_log.size(), 1u);
  EXPECT_EQ(state->model_log[0].seq, 4u);
  EXPECT_EQ(state->model_log[0].model_version, 5u);
  EXPECT_EQ(state->model_log[0].delta, delta_of(4));
}

TEST_P(StoreModelCheckpoint, AModelWithoutACheckpointLoadsAnEmptyBlobAndEveryCycle) {
  commit(cycle(1));
  commit(cycle(2, delta_of(2)));
  exec_sql("DELETE FROM model_checkpoints");
  const auto state = store_->load_project_state("p");
  ASSERT_TRUE(state && state->model);
  EXPECT_EQ(state->model->version, 2u);
  EXPECT_TRUE(state->model->model_blob.empty());  // fails to decode: the loader repairs the project
  EXPECT_EQ(state->model->checkpoint_version, 0u);
  EXPECT_EQ(state->model->checkpoint_seq, 0u);
  ASSERT_EQ(state->model_log.size(), 2u);
  EXPECT_EQ(state->model_log[0].seq, 1u);
  EXPECT_TRUE(state->model_log[0].delta.empty());  // a checkpoint cycle: NULL, read as empty
  EXPECT_EQ(state->model_log[1].delta, delta_of(2));
  // A project without a model (no cycle yet) has no log.
  create_project(*store_, "empty");
  const auto empty = store_->load_project_state("empty");
  ASSERT_TRUE(empty);
  EXPECT_FALSE(empty->model);
  EXPECT_TRUE(empty->model_log.empty());
}

}  // namespace
}  // namespace qprio::store
