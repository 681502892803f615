#include "core/tcp/model.h"

#include <gtest/gtest.h>

#include "core/tcp/pair_state.h"
#include "core/tcp/pairwise_agent.h"

namespace qprio::tcp {
namespace {

Model trained_model(AgentConfig config) {
  Model m = Model::fresh(config);
  std::vector<TestView> views(6);
  std::vector<Outcome> outcomes(6);
  for (std::size_t i = 0; i < 6; ++i) {
    views[i].is_new = i % 2 == 0;
    views[i].failure_log_odds = static_cast<double>(i % 3) - 1.0;
    views[i].duration = 1.0 + static_cast<double>(i);
    outcomes[i] = {i % 3 == 0, static_cast<double>(i)};
  }
  train_on_cycle(m, views, outcomes, 0);
  return m;
}

void expect_error(std::span<const std::uint8_t> bytes, DecodeError::Kind kind) {
  try {
    Model::from_bytes(bytes);
    FAIL() << "accepted a bad model blob";
  } catch (const DecodeError& e) {
    EXPECT_EQ(e.kind(), kind) << e.what();
  }
}

TEST(Model, FreshIsSizedToTheEncodingWithTwoActions) {
  AgentConfig joint;
  joint.split_tables = false;
  const Model j = Model::fresh(joint);
  EXPECT_EQ(j.failure.states(), failure_states() * duration_states());
  EXPECT_EQ(j.failure.actions(), 2u);
  AgentConfig split;
  split.split_tables = true;
  const Model s = Model::fresh(split);
  EXPECT_EQ(s.failure.states(), failure_states());
  EXPECT_EQ(s.duration.states(), duration_states());
  EXPECT_EQ(s.duration.actions(), 2u);
}

TEST(Model, FreshRejectsAnInvalidConfig) {
  AgentConfig c;
  c.alpha = 0.0;
  EXPECT_THROW(Model::fresh(c), ConfigError);
  c = {};
  c.gamma = 1.0;
  EXPECT_THROW(Model::fresh(c), ConfigError);
  c = {};
  c.episodes = 0;
  EXPECT_THROW(Model::fresh(c), ConfigError);
}

TEST(Model, BytesRoundTripForBothLayouts) {
  for (bool split : {false, true}) {
    AgentConfig c;
    c.split_tables = split;
    c.seed = 77;
    c.min_visits = 5;
    c.ranking = RankingRule::preference_sum;
    const Model m = trained_model(c);
    EXPECT_GT(m.pairs_trained, 0u);
    EXPECT_EQ(Model::from_bytes(m.to_bytes()), m);
  }
}

TEST(Model, TruncatedBlobIsATypedError) {
  const auto bytes = trained_model({}).to_bytes();
  for (std::size_t n : {std::size_t{0}, std::size_t{3}, std::size_t{10}, bytes.size() / 2, bytes.size() - 1}) {
    try {
      Model::from_bytes(std::span(bytes).first(n));
      FAIL() << "accepted a blob cut at " << n;
    } catch (const DecodeError&) {
    }
  }
}

TEST(Model, FlippedByteIsCorrupt) {
  auto bytes = trained_model({}).to_bytes();
  bytes[bytes.size() - 5] ^= 0x40;
  expect_error(bytes, DecodeError::Kind::corrupt);
}

TEST(Model, BadMagicIsRejected) {
  auto bytes = trained_model({}).to_bytes();
  bytes[0] = 'X';
  expect_error(bytes, DecodeError::Kind::bad_magic);
}

TEST(Model, OtherFormatVersionIsRejected) {
  auto bytes = trained_model({}).to_bytes();
  bytes[4] = 42;
  expect_error(bytes, DecodeError::Kind::wrong_version);
}

TEST(Model, OtherStateEncodingIsRejected) {
  Model m = trained_model({});
  m.encoding_version = kEncodingVersion + 1;
  expect_error(m.to_bytes(), DecodeError::Kind::wrong_version);
}

TEST(Model, TrailingBytesAreCorrupt) {
  auto bytes = trained_model({}).to_bytes();
  bytes.push_back(0);
  expect_error(bytes, DecodeError::Kind::corrupt);
}

}  // namespace
}  // namespace qprio::tcp
