#include "core/tcp/agent_model.h"

#include <gtest/gtest.h>

#include <cstring>

#include "core/tcp/pair_state.h"
#include "core/tcp/pairwise_agent.h"
#include "core/util/word_checksum.h"

namespace qprio::tcp {
namespace {

const std::string kNames[6] = {"a", "b", "c", "d", "e", "f"};

AgentModel trained_model(AgentConfig config) {
  AgentModel m = AgentModel::fresh(config);
  std::vector<TestView> views(6);
  std::vector<RankedOutcome> outcomes(6);
  for (std::uint64_t cycle = 0; cycle < 4; ++cycle) {
    for (std::size_t i = 0; i < 6; ++i) {
      views[i].is_new = i % 2 == 0 && cycle == 0;
      views[i].rule.runs_since_failure = i % 3 == 0 ? 1 : RuleKey::kNeverFailed;
      views[i].rule.expected_duration = 1.0 + static_cast<double>(i);
      views[i].rule.name = kNames[i];
      views[i].eps = 0.01;
      views[i].smith = 0.5 / (views[i].rule.expected_duration + 0.01);
      views[i].finish();
      outcomes[i] = {i % 3 == 0, static_cast<double>(i)};
    }
    train_on_cycle(m, views, outcomes, cycle);
  }
  return m;
}

void expect_error(std::span<const std::uint8_t> bytes, DecodeError::Kind kind) {
  try {
    AgentModel::from_bytes(bytes);
    FAIL() << "accepted a bad model blob";
  } catch (const DecodeError& e) {
    EXPECT_EQ(e.kind(), kind) << e.what();
  }
}

TEST(AgentModel, FreshIsSizedToTheEncodingWithTwoActions) {
  const AgentModel m = AgentModel::fresh({});
  EXPECT_EQ(m.states.states(), pair_states());
  // The page directory alone (one pointer per 64 states, seven change buckets of the history states):
  // nothing learned, nothing allocated.
  EXPECT_LT(m.states.memory_bytes(), 64u * 1024u);
  EXPECT_EQ(m.encoding_version, kEncodingVersion);
}

TEST(AgentModel, TrainingIsAntisymmetricAndCountsFailingCycles) {
  const AgentModel m = trained_model({});
  EXPECT_EQ(m.failing_cycles, 4u);
  EXPECT_EQ(m.rule_cycles, 4u);
  for (std::uint32_t s = 0; s < pair_states(); ++s) {
    const std::uint32_t ms = mirror(s);
    const StateStats &a = m.states.at(s), &b = m.states.at(ms);
    ASSERT_NEAR(a.a_first - a.b_first, -(b.a_first - b.b_first), 1e-12);
    ASSERT_EQ(a.cycles, b.cycles);
    ASSERT_LE(a.cycles, 4u);
  }
}

TEST(AgentModel, ACycleWithoutFailuresTrainsNothing) {
  AgentModel m = AgentModel::fresh({});
  std::vector<TestView> views(3);
  std::vector<RankedOutcome> outcomes = {{false, 1.0}, {false, 2.0}, {false, 0.0}};
  EXPECT_EQ(train_on_cycle(m, views, outcomes, 0), 0u);
  const AgentModel fresh = AgentModel::fresh({});
  EXPECT_EQ(m.states, fresh.states);
  EXPECT_EQ(m.states.memory_bytes(), fresh.states.memory_bytes());  // no page allocated
  EXPECT_EQ(m.failing_cycles, 0u);
  EXPECT_EQ(m.rule_cycles, 0u);
  // It still counts toward the project's failure rates (three first runs, no failure).
  EXPECT_EQ(m.runs_seen, 3u);
  EXPECT_EQ(m.first_runs_seen, 3u);
  EXPECT_EQ(m.failures_seen, 0u);
  EXPECT_DOUBLE_EQ(m.failure_prior().known, 0.5 / 4.0);
}

TEST(AgentModel, ApfdcGainIsTheExchangeArgument) {
  // a fails (2 s), b passes (3 s): a first saves b's 3 s of a's detection, over total 5 s and 1 failure.
  EXPECT_DOUBLE_EQ(apfdc_gain({true, 2.0}, {false, 3.0}, 5.0, 1), 3.0 / 5.0);
  EXPECT_DOUBLE_EQ(apfdc_gain({false, 3.0}, {true, 2.0}, 5.0, 1), -3.0 / 5.0);
  // Both fail: the shorter first wins by the difference of durations.
  EXPECT_DOUBLE_EQ(apfdc_gain({true, 1.0}, {true, 4.0}, 5.0, 2), 3.0 / 10.0);
  EXPECT_DOUBLE_EQ(apfdc_gain({false, 1.0}, {false, 4.0}, 5.0, 2), 0.0);
}

// A version-1 blob (the seed agent's two tables) decodes into a fresh model of the current kind that keeps
// the stored hyperparameters; min_visits, which sat where min_failing_cycles is now, gets the new default.
TEST(AgentModel, VersionOneBlobDecodesIntoAFreshModelKeepingTheConfig) {
  ByteWriter body;
  body.f64(0.25);  // alpha
  body.f64(0.0);   // gamma
  body.f64(0.1);   // epsilon
  body.f64(0.05);  // tie_reward
  body.u8(1);      // step_rule
  body.f64(0.0);   // alpha_floor
  body.u8(1);      // update_both_actions
  body.u8(1);      // split_tables
  body.u8(0);      // ranking
  body.u32(1);     // min_visits
  body.u32(1);     // episodes
  body.u32(5000);  // max_pairs
  body.u32(32);    // partners_per_failure
  body.u32(1500);  // preference_sum_cap
  body.u64(99);    // seed
  body.u32(3);     // encoding version 3
  body.u64(1234);  // pairs trained
  for (int t = 0; t < 2; ++t) {  // two tables of one state, as the old layout wrote them
    body.u64(1);
    body.u64(2);
    body.f64(0.5);
    body.f64(-0.5);
    body.u32(3);
    body.u32(3);
  }
  ByteWriter w;
  const std::uint8_t magic[4] = {'Q', 'P', 'R', 'M'};
  w.raw(magic);
  w.u32(1);
  w.u64(fnv1a64(body.bytes()));
  w.raw(body.bytes());
  const AgentModel m = AgentModel::from_bytes(w.bytes());
  AgentConfig want;
  want.alpha = 0.25;
  want.max_pairs = 5000;
  want.seed = 99;
  EXPECT_EQ(m, AgentModel::fresh(want));
  EXPECT_EQ(m.pairs_trained, 0u);
}

// The body a version-3 blob held: today's fields, then every reached state (both of each mirrored pair).
constexpr std::size_t kHeaderBytes = 16, kBeforeChange = 162;
constexpr std::size_t kChangeBytes = AgentModel::kChangeCells * 16 + 8 + 4 * 8;
std::vector<std::uint8_t> body_with_every_state(const AgentModel& m) {
  const std::vector<std::uint8_t> v4 = m.to_bytes();
  constexpr std::size_t kBeforeTable = kBeforeChange + kChangeBytes + 8;  // then the count of stored states
  ByteWriter body;
  body.raw(std::span<const std::uint8_t>(v4).subspan(kHeaderBytes, kBeforeTable));
  std::uint64_t reached = 0;
  m.states.for_each_reached([&](std::size_t, const StateStats&) { ++reached; });
  body.u64(reached);
  m.states.for_each_reached([&](std::size_t s, const StateStats& st) {
    body.u32(static_cast<std::uint32_t>(s));
    body.u32(st.cycles);
    body.f64(st.b_first);
    body.f64(st.a_first);
    body.f64(st.cycle_sq);
  });
  return body.bytes();
}

std::vector<std::uint8_t> blob_of(std::uint32_t version, const std::vector<std::uint8_t>& body) {
  ByteWriter w;
  const std::uint8_t magic[4] = {'Q', 'P', 'R', 'M'};
  w.raw(magic);
  w.u32(version);
  w.u64(fnv1a64(body));
  w.raw(body);
  return w.bytes();
}

// A version-3 blob held every reached state under a byte-wise FNV-1a checksum: it decodes into the same model.
TEST(AgentModel, VersionThreeBlobWithEveryStateAndTheByteChecksumDecodes) {
  const AgentModel trained = trained_model({});
  const std::vector<std::uint8_t> v3 = blob_of(3, body_with_every_state(trained));
  EXPECT_EQ(AgentModel::from_bytes(v3), trained);
  EXPECT_LT(trained.to_bytes().size(), v3.size());  // version 4 stores one state of each mirrored pair
}

// Training keeps the table antisymmetric, which lets a blob store half of it: every reached state's
// mirror holds its stats with the two actions swapped.
TEST(AgentModel, TrainingKeepsEveryMirroredStateSwapped) {
  const AgentModel trained = trained_model({});
  std::size_t checked = 0;
  trained.states.for_each_reached([&](std::size_t s, const StateStats& st) {
    const StateStats& m = trained.states.at(mirror(static_cast<std::uint32_t>(s)));
    ASSERT_EQ(m.cycles, st.cycles) << "state " << s;
    ASSERT_EQ(m.a_first, st.b_first) << "state " << s;
    ASSERT_EQ(m.b_first, st.a_first) << "state " << s;
    ASSERT_EQ(m.cycle_sq, st.cycle_sq) << "state " << s;
    ++checked;
  });
  EXPECT_GT(checked, 4u);
}

// The word checksum catches every single-bit flip of the body, in the table and in its tail bytes.
TEST(AgentModel, EveryFlippedBitOfTheBodyIsCorrupt) {
  const auto bytes = trained_model({}).to_bytes();
  ASSERT_GT(bytes.size(), 64u);
  for (std::size_t at : {std::size_t{16}, std::size_t{17}, bytes.size() / 2, bytes.size() - 9, bytes.size() - 1}) {
    for (int bit = 0; bit < 8; ++bit) {
      auto flipped = bytes;
      flipped[at] ^= static_cast<std::uint8_t>(1u << bit);
      expect_error(flipped, DecodeError::Kind::corrupt);
    }
  }
}

// A version-4 blob that stores the upper state of a mirrored pair is corrupt: it would hide its lower one.
TEST(AgentModel, AStateStoredInPlaceOfItsLowerMirrorIsCorrupt) {
  const AgentModel trained = trained_model({});
  std::vector<std::uint8_t> body = body_with_every_state(trained);  // both of each pair: not canonical
  ByteWriter w;
  const std::uint8_t magic[4] = {'Q', 'P', 'R', 'M'};
  w.raw(magic);
  w.u32(AgentModel::kFormatVersion);
  w.u64(util::word_checksum64(body));
  w.raw(body);
  expect_error(w.bytes(), DecodeError::Kind::corrupt);
}

// A version-2 blob (before the change prior): today's body without the change cells and the change
// rules' sums, and its table sized to the history states alone. It decodes into the same model, with no
// change evidence.
TEST(AgentModel, VersionTwoBlobDecodesWithoutChangeEvidence) {
  const AgentModel trained = trained_model({});
  std::vector<std::uint8_t> body = body_with_every_state(trained);
  body.erase(body.begin() + kBeforeChange, body.begin() + kBeforeChange + kChangeBytes);
  const std::uint64_t history_states = history_pair_states();
  std::memcpy(body.data() + kBeforeChange, &history_states, sizeof history_states);
  const AgentModel m = AgentModel::from_bytes(blob_of(2, body));
  EXPECT_EQ(m, trained);
  EXPECT_EQ(m.change_rule_cycles, 0u);
  EXPECT_EQ(m.states.states(), pair_states());
}

// The decisions a ranking reads (AgentModel::decisions) equal the evidence gate's on every state, after
// training and after decoding; a table written by hand leaves them stale, and that is visible.
void expect_decisions_match_the_gate(const AgentModel& m) {
  ASSERT_TRUE(m.decisions_current());
  std::size_t learned = 0;
  for (std::size_t s = 0; s < m.states.states(); ++s) {
    const auto p = state_preference(m, static_cast<std::uint32_t>(s));
    const std::int8_t want = !p ? 0 : (*p > 0 ? 1 : -1);
    ASSERT_EQ(m.decisions.by_state[s], want) << "state " << s;
    learned += want != 0;
  }
  std::size_t counted = 0;
  for (std::uint32_t c : m.decisions.by_category_pair) counted += c;
  EXPECT_EQ(counted, learned);
}

TEST(AgentModel, DecisionsFollowTrainingAndDecoding) {
  AgentConfig config;
  config.min_failing_cycles = 1;
  config.evidence_z = 0.0;
  const AgentModel m = trained_model(config);
  expect_decisions_match_the_gate(m);
  expect_decisions_match_the_gate(AgentModel::from_bytes(m.to_bytes()));
  AgentModel by_hand = m;
  by_hand.states.write(0).a_first += 1.0;
  EXPECT_FALSE(by_hand.decisions_current());
}

TEST(AgentModel, FreshRejectsAnInvalidConfig) {
  AgentConfig c;
  c.alpha = 0.0;
  EXPECT_THROW(AgentModel::fresh(c), ConfigError);
  c = {};
  c.gamma = 1.0;
  EXPECT_THROW(AgentModel::fresh(c), ConfigError);
  c = {};
  c.episodes = 0;
  EXPECT_THROW(AgentModel::fresh(c), ConfigError);
}

TEST(AgentModel, BytesRoundTripWithEveryConfigField) {
  AgentConfig c;
  c.seed = 77;
  c.min_failing_cycles = 5;
  c.evidence_z = 1.5;
  c.new_tests = NewTestPlacement::last;
  c.recency_horizon = 7;
  c.choose_rule = false;
  c.ranking = RankingRule::preference_sum;
  const AgentModel m = trained_model(c);
  EXPECT_GT(m.pairs_trained, 0u);
  EXPECT_EQ(AgentModel::from_bytes(m.to_bytes()), m);
  EXPECT_EQ(AgentModel::from_bytes(trained_model({}).to_bytes()), trained_model({}));
}

TEST(AgentModel, TruncatedBlobIsATypedError) {
  const auto bytes = trained_model({}).to_bytes();
  for (std::size_t n : {std::size_t{0}, std::size_t{3}, std::size_t{10}, bytes.size() / 2, bytes.size() - 1}) {
    try {
      AgentModel::from_bytes(std::span(bytes).first(n));
      FAIL() << "accepted a blob cut at " << n;
    } catch (const DecodeError&) {
    }
  }
}

TEST(AgentModel, FlippedByteIsCorrupt) {
  auto bytes = trained_model({}).to_bytes();
  bytes[bytes.size() - 5] ^= 0x40;
  expect_error(bytes, DecodeError::Kind::corrupt);
}

TEST(AgentModel, BadMagicIsRejected) {
  auto bytes = trained_model({}).to_bytes();
  bytes[0] = 'X';
  expect_error(bytes, DecodeError::Kind::bad_magic);
}

TEST(AgentModel, OtherFormatVersionIsRejected) {
  auto bytes = trained_model({}).to_bytes();
  bytes[4] = 42;
  expect_error(bytes, DecodeError::Kind::wrong_version);
}

TEST(AgentModel, OtherStateEncodingIsRejected) {
  AgentModel m = trained_model({});
  m.encoding_version = kEncodingVersion + 1;
  expect_error(m.to_bytes(), DecodeError::Kind::wrong_version);
}

TEST(AgentModel, TrailingBytesAreCorrupt) {
  auto bytes = trained_model({}).to_bytes();
  bytes.push_back(0);
  expect_error(bytes, DecodeError::Kind::corrupt);
}

}  // namespace
}  // namespace qprio::tcp
