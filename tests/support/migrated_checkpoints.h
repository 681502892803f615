// What both backends' model-checkpoint migrations (SQLite 12, PostgreSQL 7) must leave, read through the
// Store: a database of two projects ("alpha": three cycles and a model of version 3, blob ab cd ef,
// hyperparameters {"a":1}; "beta": a model of version 7, blob 01 02, no cycle) loads each blob as the
// checkpoint at its newest cycle with no deltas; a delta cycle after the migration is read onto the
// migrated checkpoint, and a checkpoint cycle supersedes it. One check, so the backends cannot drift.
#pragma once

#include <gtest/gtest.h>

#include "server/store/store.h"
#include "tests/support/store_fixture.h"

namespace qprio::testing {

inline void expect_migrated_checkpoints_load_and_take_deltas(store::Store& store) {
  using store::Blob;
  auto state = store.load_project_state("alpha");
  ASSERT_TRUE(state && state->model);
  EXPECT_EQ(state->model->model_blob, (Blob{0xab, 0xcd, 0xef}));
  EXPECT_EQ(state->model->version, 3u);
  EXPECT_EQ(state->model->checkpoint_version, 3u);
  EXPECT_EQ(state->model->checkpoint_seq, 3u);
  EXPECT_EQ(state->model->hyperparameters, "{\"a\":1}");
  EXPECT_EQ(state->model->cycles_seen, 3u);
  EXPECT_TRUE(state->model_log.empty());
  const auto beta = store.load_project_state("beta");
  ASSERT_TRUE(beta && beta->model);
  EXPECT_EQ(beta->model->model_blob, (Blob{0x01, 0x02}));
  EXPECT_EQ(beta->model->checkpoint_seq, 0u);
  EXPECT_TRUE(beta->model_log.empty());

  store::NewCycle fourth = make_cycle("alpha", "c4", 2, 4);
  fourth.base_model_version = 3;
  fourth.model_delta = Blob{0x44};
  ASSERT_TRUE(store.commit_cycle(fourth).committed);
  state = store.load_project_state("alpha");
  ASSERT_TRUE(state && state->model);
  EXPECT_EQ(state->model->model_blob, (Blob{0xab, 0xcd, 0xef}));
  ASSERT_EQ(state->model_log.size(), 1u);
  EXPECT_EQ(state->model_log[0].seq, 4u);
  EXPECT_EQ(state->model_log[0].model_version, 4u);
  EXPECT_EQ(state->model_log[0].delta, (Blob{0x44}));
  ASSERT_TRUE(store.commit_cycle(make_cycle("alpha", "c5", 2, 5)).committed);
  state = store.load_project_state("alpha");
  ASSERT_TRUE(state && state->model);
  EXPECT_EQ(state->model->model_blob, make_cycle("alpha", "c5", 2, 5).model.model_blob);
  EXPECT_EQ(state->model->checkpoint_seq, 5u);
  EXPECT_TRUE(state->model_log.empty());
}

}  // namespace qprio::testing
