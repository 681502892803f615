#include "core/tcp/agent_model.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "core/tcp/pair_state.h"
#include "core/tcp/pairwise_agent.h"
#include "core/util/word_checksum.h"
#include "tests/support/random_views.h"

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
    const rl::StateValues &a = m.states.at(s), &b = m.states.at(ms);
    ASSERT_NEAR(a.gain_sum(), -b.gain_sum(), 1e-12);
    ASSERT_EQ(a.batches, b.batches);
    ASSERT_LE(a.batches, 4u);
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

// Each pair of a failing cycle is one visit of its state and one of the mirrored state (twice one state when
// the pair is its own mirror), every visit updating both actions: the visits sum to twice the pairs, and
// each Q is the mean reward of its action over the state's visits.
TEST(AgentModel, EveryPairVisitsItsStateAndItsMirror) {
  const AgentModel m = trained_model({});
  std::uint64_t visits = 0;
  m.states.for_each_reached([&](std::size_t, const rl::StateValues& v) {
    visits += v.visits;
    ASSERT_GE(v.visits, v.batches);
    ASSERT_DOUBLE_EQ(v.q(1) - v.q(0), v.gain_sum() / v.visits);
  });
  EXPECT_EQ(visits, 2 * m.pairs_trained);
}

// The layouts before version 5, written here as those versions wrote them, for the decoding of old blobs:
// the seed agent's settings first (values the agent no longer reads), then (from 2) the settings added
// since, the counters, (from 3) the change prior's evidence and the table, whose states carried no visit
// count; version 4 stored only the lower state of each mirrored pair and checksummed by words.
struct LegacySettings {
  double alpha = 0.25;
  std::uint8_t ranking = 1;    // preference_sum
  std::uint8_t new_tests = 3;  // last
  std::uint32_t episodes = 7;
};

void write_legacy_config(ByteWriter& body, std::uint32_t version, const AgentConfig& c, const LegacySettings& old) {
  body.f64(old.alpha);
  body.f64(0.0);   // gamma
  body.f64(0.1);   // epsilon
  body.f64(0.05);  // tie_reward
  body.u8(1);      // step_rule
  body.f64(0.0);   // alpha_floor
  body.u8(1);      // update_both_actions
  body.u8(1);      // split_tables
  body.u8(old.ranking);
  body.u32(version == 1 ? 1 : c.min_failing_cycles);  // version 1: the seed agent's min_visits
  body.u32(old.episodes);
  body.u32(c.max_pairs);
  body.u32(32);    // partners_per_failure
  body.u32(1500);  // preference_sum_cap
  body.u64(c.seed);
  if (version == 1) return;
  body.f64(c.evidence_z);
  body.u8(old.new_tests);
  body.u32(c.recency_horizon);
  body.u8(c.choose_rule);
}

std::vector<std::uint8_t> legacy_body(std::uint32_t version, const AgentModel& m, const LegacySettings& old = {}) {
  ByteWriter body;
  write_legacy_config(body, version, m.config, old);
  body.u32(m.encoding_version);
  for (std::uint64_t v : {m.pairs_trained, m.failing_cycles, m.rule_cycles}) body.u64(v);
  body.f64(m.rule_diff_sum);
  body.f64(m.rule_diff_sq);
  for (std::uint64_t v : {m.runs_seen, m.failures_seen, m.first_runs_seen, m.first_failures_seen}) body.u64(v);
  if (version >= 3) {
    for (const AgentModel::ChangeCell& c : m.change_cells) {
      body.f64(c.runs);
      body.f64(c.failures);
    }
    body.u64(m.change_rule_cycles);
    for (double d : m.change_rule_sum) body.f64(d);
  }
  body.u64(version >= 3 ? pair_states() : history_pair_states());
  const auto stored = [&](std::size_t s) { return version < 4 || mirror(static_cast<std::uint32_t>(s)) >= s; };
  std::uint64_t count = 0;
  m.states.for_each_reached([&](std::size_t s, const rl::StateValues&) { count += stored(s) ? 1 : 0; });
  body.u64(count);
  m.states.for_each_reached([&](std::size_t s, const rl::StateValues& v) {
    if (!stored(s)) return;
    body.u32(static_cast<std::uint32_t>(s));
    body.u32(v.batches);
    body.f64(v.sum[0]);  // b_first
    body.f64(v.sum[1]);  // a_first
    body.f64(v.batch_gain_sq);
  });
  return body.bytes();
}

std::vector<std::uint8_t> blob_of(std::uint32_t version, const std::vector<std::uint8_t>& body) {
  ByteWriter w;
  const std::uint8_t magic[4] = {'Q', 'P', 'R', 'M'};
  w.raw(magic);
  w.u32(version);
  w.u64(version >= 4 ? util::word_checksum64(body) : fnv1a64(body));
  w.raw(body);
  return w.bytes();
}

// What an old blob of `m` decodes into: the same model, each state with one visit per failing cycle that
// reached it (the layouts before 5 counted none), and no first-failure rule evidence (before 6 there was none).
AgentModel with_visits_of_old_blobs(AgentModel m) {
  std::vector<std::size_t> reached;
  m.states.for_each_reached([&](std::size_t s, const rl::StateValues&) { reached.push_back(s); });
  for (std::size_t s : reached) m.states.write(s).visits = m.states.at(s).batches;
  m.first_failure_diff_sum = 0.0;
  return m;
}

// `bytes` (a blob or a delta of today's layout) with the 8 bytes of `value` taken out of its body, the
// header's version set to `version` and the body's word checksum redone: the layout before `value`'s field
// was added. `value` must occur once in the body.
std::vector<std::uint8_t> without_field(std::vector<std::uint8_t> bytes, double value, std::uint32_t version) {
  std::uint8_t pattern[8];
  std::memcpy(pattern, &value, 8);
  const auto at = std::search(bytes.begin() + 16, bytes.end(), pattern, pattern + 8);
  EXPECT_NE(at, bytes.end());
  EXPECT_EQ(std::search(at + 1, bytes.end(), pattern, pattern + 8), bytes.end()) << "the value occurs twice";
  bytes.erase(at, at + 8);
  std::memcpy(bytes.data() + 4, &version, 4);
  const std::uint64_t checksum = util::word_checksum64(std::span<const std::uint8_t>(bytes).subspan(16));
  std::memcpy(bytes.data() + 8, &checksum, 8);
  return bytes;
}

// A version-1 blob (the seed agent's two tables) decodes into a fresh model of the current kind that keeps
// the settings it shares with today's (max_pairs, seed) and drops the rest; min_visits, which sat where
// min_failing_cycles is now, gets the current default.
TEST(AgentModel, VersionOneBlobDecodesIntoAFreshModelKeepingTheSettingsItShares) {
  AgentConfig stored;
  stored.max_pairs = 5000;
  stored.seed = 99;
  ByteWriter body;
  write_legacy_config(body, 1, stored, LegacySettings{});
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
  const AgentModel m = AgentModel::from_bytes(blob_of(1, body.bytes()));
  EXPECT_EQ(m, AgentModel::fresh(stored));
  EXPECT_EQ(m.pairs_trained, 0u);
}

// Versions 2 to 4 decode into the model they stored, whatever the settings that are gone said (a
// preference-sum ranking, new tests last, other legacy values): those are read past and dropped.
TEST(AgentModel, OlderBlobsDecodeIntoTheSameModelDroppingTheSettingsThatAreGone) {
  AgentConfig config;
  config.min_failing_cycles = 2;
  config.evidence_z = 1.5;
  config.recency_horizon = 7;
  config.choose_rule = false;
  config.seed = 41;
  // The 6-test cycles have 9 pairs with a failure: all of them learned, and a weighted sample of 4.
  for (const std::uint32_t max_pairs : {9u, 4u}) {
    config.max_pairs = max_pairs;
    const AgentModel trained = trained_model(config);
    for (std::uint32_t version = 3; version <= 4; ++version) {
      const AgentModel m = AgentModel::from_bytes(blob_of(version, legacy_body(version, trained)));
      EXPECT_EQ(m, with_visits_of_old_blobs(trained)) << "version " << version;
      EXPECT_EQ(m.config, config);
      expect_decisions_match_the_gate(m);
      // Every decision reads the sums, which the old blob held exactly: the same ranking decisions.
      for (std::uint32_t s = 0; s < pair_states(); ++s)
        ASSERT_EQ(state_preference(m, s), state_preference(trained, s)) << "version " << version << " state " << s;
    }
  }
}

// A version-2 blob (before the change prior): no change cells nor change rules' sums, and its table sized
// to the history states alone. It decodes into the same model, with no change evidence.
TEST(AgentModel, VersionTwoBlobDecodesWithoutChangeEvidence) {
  const AgentModel trained = trained_model({});
  const AgentModel m = AgentModel::from_bytes(blob_of(2, legacy_body(2, trained)));
  EXPECT_EQ(m, with_visits_of_old_blobs(trained));
  EXPECT_EQ(m.change_rule_cycles, 0u);
  EXPECT_EQ(m.states.states(), pair_states());
}

// A version-5 blob (before the first-failure rule comparison) decodes into the same model with none: a
// subset's prior then follows latest_failure until the cycles learned after the upgrade say otherwise.
TEST(AgentModel, VersionFiveBlobDecodesWithoutFirstFailureRuleEvidence) {
  AgentModel trained = trained_model({});
  ASSERT_EQ(trained.rule_cycles, 4u);
  trained.first_failure_diff_sum = -1.0 / 3.0;  // a value whose bytes occur nowhere else in the blob
  const AgentModel m = AgentModel::from_bytes(without_field(trained.to_bytes(), trained.first_failure_diff_sum, 5));
  AgentModel want = trained;
  want.first_failure_diff_sum = 0.0;
  EXPECT_EQ(m, want);
  EXPECT_EQ(AgentModel::from_bytes(trained.to_bytes()), trained);
}

// Each cycle adds a difference of two shares in [0, 1]: a sum larger in size than the cycles it sums, or
// not finite, is damage.
TEST(AgentModel, AFirstFailureSumLargerThanItsCyclesOrNotFiniteIsCorrupt) {
  AgentModel m = trained_model({});
  for (const double bad : {5.0, -4.5, std::nan(""), std::numeric_limits<double>::infinity()}) {
    m.first_failure_diff_sum = bad;
    expect_error(m.to_bytes(), DecodeError::Kind::corrupt);
  }
  m.first_failure_diff_sum = -4.0;  // every one of the 4 cycles at the extreme
  EXPECT_EQ(AgentModel::from_bytes(m.to_bytes()), m);
}

// Version 3 held every reached state under a byte-wise FNV-1a checksum; from version 4 the lower state of
// each mirrored pair stands for both, which keeps today's blob the smaller despite its visit counts.
TEST(AgentModel, TodaysBlobStoresOneStateOfEachMirroredPair) {
  const AgentModel trained = trained_model({});
  EXPECT_LT(trained.to_bytes().size(), blob_of(3, legacy_body(3, trained)).size());
}

// Training keeps the table antisymmetric, which lets a blob store half of it: every reached state's
// mirror holds its values with the two actions swapped.
TEST(AgentModel, TrainingKeepsEveryMirroredStateSwapped) {
  const AgentModel trained = trained_model({});
  std::size_t checked = 0;
  trained.states.for_each_reached([&](std::size_t s, const rl::StateValues& v) {
    const rl::StateValues& m = trained.states.at(mirror(static_cast<std::uint32_t>(s)));
    ASSERT_EQ(m.batches, v.batches) << "state " << s;
    ASSERT_EQ(m.visits, v.visits) << "state " << s;
    ASSERT_EQ(m.sum[1], v.sum[0]) << "state " << s;
    ASSERT_EQ(m.sum[0], v.sum[1]) << "state " << s;
    ASSERT_EQ(m.batch_gain_sq, v.batch_gain_sq) << "state " << s;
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

// A blob of version 4 or later that stores the upper state of a mirrored pair is corrupt: it would hide its
// lower one.
TEST(AgentModel, AStateStoredInPlaceOfItsLowerMirrorIsCorrupt) {
  const AgentModel trained = trained_model({});
  std::vector<std::uint8_t> every_state = legacy_body(3, trained);  // both of each pair: not canonical
  expect_error(blob_of(4, every_state), DecodeError::Kind::corrupt);
}

// A state with fewer visits than the failing cycles that reached it is corrupt.
TEST(AgentModel, FewerVisitsThanCyclesIsCorrupt) {
  AgentModel m = trained_model({});
  std::size_t lowest = m.states.states();
  m.states.for_each_reached([&](std::size_t s, const rl::StateValues&) { lowest = std::min(lowest, s); });
  ASSERT_LT(lowest, m.states.states());  // stored: its mirror, reached too, is not lower
  m.states.write(lowest).visits = m.states.at(lowest).batches - 1;
  expect_error(m.to_bytes(), DecodeError::Kind::corrupt);
}

TEST(AgentModel, DecisionsFollowTrainingAndDecoding) {
  AgentConfig config;
  config.min_failing_cycles = 1;
  config.evidence_z = 0.0;
  const AgentModel m = trained_model(config);
  expect_decisions_match_the_gate(m);
  expect_decisions_match_the_gate(AgentModel::from_bytes(m.to_bytes()));
  AgentModel by_hand = m;
  by_hand.states.write(0).sum[1] += 1.0;
  EXPECT_FALSE(by_hand.decisions_current());
}

TEST(AgentModel, FreshRejectsAnInvalidConfig) {
  AgentConfig c;
  c.min_failing_cycles = 0;
  EXPECT_THROW(AgentModel::fresh(c), ConfigError);
  c = {};
  c.evidence_z = std::nan("");
  EXPECT_THROW(AgentModel::fresh(c), ConfigError);
  c = {};
  c.max_pairs = 0;
  EXPECT_THROW(AgentModel::fresh(c), ConfigError);
}

TEST(AgentModel, BytesRoundTripWithEveryConfigField) {
  AgentConfig c;
  c.seed = 77;
  c.min_failing_cycles = 5;
  c.evidence_z = 1.5;
  c.recency_horizon = 7;
  c.choose_rule = false;
  c.max_pairs = 4;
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

// ---- deltas (AgentModel::delta_bytes / apply_delta): what a commit stores between checkpoints ----

// One seeded cycle of random views (with a change, so the change cells and change priors learn too) and
// outcomes with a few failures, trained into `m`.
void train_random_cycle(AgentModel& m, rl::Rng& rng, std::uint64_t cycle) {
  static const std::vector<std::string> names = {"t0", "t1", "t2", "t3", "t4", "t5", "t6", "t7", "t8", "t9"};
  const std::vector<TestView> views = testing::random_views(rng, 12, names, true);
  std::vector<RankedOutcome> outcomes(views.size());
  for (auto& o : outcomes) o = {rng.below(4) == 0, 0.5 + static_cast<double>(rng.below(8))};
  outcomes[rng.below(outcomes.size())].failed = true;
  train_on_cycle(m, views, outcomes, cycle, true);
}

AgentConfig quick_gate() {
  AgentConfig config;
  config.min_failing_cycles = 1;
  config.evidence_z = 0.0;
  return config;
}

TEST(AgentModelDelta, ADeltaAppliedToItsBaseGivesTheTrainedCopyAtEveryCycle) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    rl::Rng rng(seed);
    AgentModel trained = AgentModel::fresh(quick_gate());
    // What a loader holds: a decoded checkpoint with each cycle's delta applied in turn.
    AgentModel loaded = AgentModel::from_bytes(trained.to_bytes());
    for (std::uint64_t cycle = 0; cycle < 30; ++cycle) {
      const AgentModel base = trained;
      train_random_cycle(trained, rng, cycle);
      const auto delta = trained.delta_bytes(base);
      ASSERT_TRUE(delta.has_value());
      loaded.apply_delta(*delta);
      ASSERT_EQ(loaded, trained) << "seed " << seed << " cycle " << cycle;
      ASSERT_EQ(loaded.to_bytes(), trained.to_bytes()) << "seed " << seed << " cycle " << cycle;
      expect_decisions_match_the_gate(loaded);
    }
  }
}

TEST(AgentModelDelta, ADeltaHoldsWhatOneCycleChangedNotTheWholeTable) {
  rl::Rng rng(7);
  AgentModel m = AgentModel::fresh(quick_gate());
  for (std::uint64_t cycle = 0; cycle < 40; ++cycle) train_random_cycle(m, rng, cycle);
  const AgentModel base = m;
  // Untouched: the settings and counters alone, no cell and no state.
  const auto nothing = m.delta_bytes(base);
  ASSERT_TRUE(nothing.has_value());
  AgentModel same = base;
  same.apply_delta(*nothing);
  EXPECT_EQ(same, base);
  train_random_cycle(m, rng, 40);
  const auto delta = m.delta_bytes(base);
  ASSERT_TRUE(delta.has_value());
  std::size_t changed = 0, reached = 0;
  m.states.for_each_reached([&](std::size_t s, const rl::StateValues& v) {
    if (mirror(static_cast<std::uint32_t>(s)) < s) return;
    ++reached;
    if (!(base.states.at(s) == v)) ++changed;
  });
  ASSERT_GT(changed, 0u);
  ASSERT_LT(changed, reached);
  // The states part is one 36-byte record per changed lower state; cells and header are bounded.
  EXPECT_LE(delta->size(), nothing->size() + changed * 36 + AgentModel::kChangeCells * 20);
  EXPECT_LT(delta->size(), m.to_bytes().size());
}

TEST(AgentModelDelta, AChangedCellOrRuleSumTravelsInTheDelta) {
  const AgentModel base = trained_model(quick_gate());
  AgentModel m = base;
  m.change_cells[17] = {3.0, 1.0};
  m.change_cells[AgentModel::kChangeCells - 1] = {2.0, 2.0};
  m.change_rule_cycles = 9;
  m.change_rule_sum = {0.1, 0.2, 0.3, 0.4};
  m.first_failure_diff_sum = -0.75;
  m.failures_seen += 1;
  m.runs_seen += 1;
  AgentModel applied = base;
  applied.apply_delta(*m.delta_bytes(base));
  EXPECT_EQ(applied, m);
}

// A delta written before the first-failure rule comparison (delta version 1) still applies: it leaves the
// base's sum as it was (the checkpoint it follows was written by the same older build, with none).
TEST(AgentModelDelta, AVersionOneDeltaLeavesTheFirstFailureSumOfItsBase) {
  const AgentModel base = trained_model(quick_gate());
  AgentModel m = base;
  m.change_rule_sum = {0.1, 0.2, 0.3, 0.4};
  m.first_failure_diff_sum = -1.0 / 3.0;
  const auto old_delta = without_field(*m.delta_bytes(base), m.first_failure_diff_sum, 1);
  AgentModel applied = base;
  applied.apply_delta(old_delta);
  AgentModel want = m;
  want.first_failure_diff_sum = base.first_failure_diff_sum;
  EXPECT_EQ(applied, want);
}

TEST(AgentModelDelta, ADeltaLongerThanTheLimitIsNotWritten) {
  rl::Rng rng(8);
  AgentModel m = AgentModel::fresh(quick_gate());
  for (std::uint64_t cycle = 0; cycle < 5; ++cycle) train_random_cycle(m, rng, cycle);
  const AgentModel base = m;
  train_random_cycle(m, rng, 5);
  const auto whole = m.delta_bytes(base);
  ASSERT_TRUE(whole.has_value());
  EXPECT_TRUE(m.delta_bytes(base, whole->size()).has_value());
  EXPECT_FALSE(m.delta_bytes(base, whole->size() - 1).has_value());
}

TEST(AgentModelDelta, TablesOfAnotherShapeHaveNoDelta) {
  const AgentModel base = trained_model({});
  AgentModel other = base;
  other.states = rl::PagedQTable(history_pair_states());
  EXPECT_FALSE(other.delta_bytes(base).has_value());
  AgentModel encoded = base;
  encoded.encoding_version = kEncodingVersion + 1;
  EXPECT_FALSE(encoded.delta_bytes(base).has_value());
}

void expect_delta_error(const AgentModel& onto, std::span<const std::uint8_t> bytes, DecodeError::Kind kind) {
  AgentModel m = onto;
  try {
    m.apply_delta(bytes);
    FAIL() << "applied a bad model delta";
  } catch (const DecodeError& e) {
    EXPECT_EQ(e.kind(), kind) << e.what();
  }
  EXPECT_EQ(m, onto) << "a refused delta changed the model";
}

TEST(AgentModelDelta, EveryFlippedBitOfADeltaIsRefusedAndLeavesTheModelAsItWas) {
  rl::Rng rng(5);
  AgentModel m = AgentModel::fresh(quick_gate());
  train_random_cycle(m, rng, 0);
  const AgentModel base = m;
  train_random_cycle(m, rng, 1);
  const auto delta = *m.delta_bytes(base);
  for (std::size_t at = 16; at < delta.size(); at += 7) {
    auto flipped = delta;
    flipped[at] ^= 0x10;
    expect_delta_error(base, flipped, DecodeError::Kind::corrupt);
  }
}

TEST(AgentModelDelta, ATruncatedDeltaIsATypedError) {
  rl::Rng rng(6);
  AgentModel m = AgentModel::fresh(quick_gate());
  const AgentModel base = m;
  train_random_cycle(m, rng, 0);
  const auto delta = *m.delta_bytes(base);
  for (std::size_t keep : {std::size_t{0}, std::size_t{3}, std::size_t{15}}) {
    const std::span<const std::uint8_t> cut(delta.data(), keep);
    AgentModel onto = base;
    EXPECT_THROW(onto.apply_delta(cut), DecodeError) << keep;
  }
}

TEST(AgentModelDelta, AModelBlobIsNotADelta) {
  const AgentModel m = trained_model({});
  expect_delta_error(m, m.to_bytes(), DecodeError::Kind::bad_magic);
  auto future = *m.delta_bytes(m);
  future[4] = 42;
  expect_delta_error(m, future, DecodeError::Kind::wrong_version);
}

TEST(AgentModelDelta, ADeltaForATableOfAnotherShapeIsCorrupt) {
  const AgentModel base = trained_model({});
  AgentModel legacy = base;
  legacy.states = rl::PagedQTable(history_pair_states());
  legacy.refresh_decisions();
  expect_delta_error(legacy, *base.delta_bytes(base), DecodeError::Kind::corrupt);
}

}  // namespace
}  // namespace qprio::tcp
