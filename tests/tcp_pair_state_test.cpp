#include "core/tcp/pair_state.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/rl/rng.h"

namespace qprio::tcp {
namespace {

std::vector<TestView> random_views(std::uint64_t seed, std::size_t n) {
  rl::Rng rng(seed);
  std::vector<TestView> views;
  for (std::size_t i = 0; i < n; ++i) {
    TestView v;
    v.is_new = rng.below(4) == 0;
    v.last_failed = rng.below(2) == 1;
    v.failures_last10 = static_cast<std::uint8_t>(rng.below(11));
    v.failure_log_odds = rng.uniform() * 8.0 - 4.0;
    v.lifetime_log_odds = rng.uniform() * 8.0 - 4.0;
    v.duration = rng.below(5) == 0 ? 0.0 : rng.uniform() * 100.0;
    views.push_back(v);
  }
  return views;
}

TEST(PairState, MirrorOfPairIsStateOfSwappedPair) {
  const auto views = random_views(3, 60);
  for (const auto& a : views) {
    for (const auto& b : views) {
      const PairStates ab = encode(a, b), ba = encode(b, a);
      ASSERT_EQ(ba.failure, mirror_failure(ab.failure));
      ASSERT_EQ(ba.duration, mirror_duration(ab.duration));
    }
  }
}

TEST(PairState, MirrorIsAnInvolutionWithinTheTable) {
  for (std::uint32_t s = 0; s < failure_states(); ++s) {
    ASSERT_LT(mirror_failure(s), failure_states());
    ASSERT_EQ(mirror_failure(mirror_failure(s)), s);
  }
  for (std::uint32_t s = 0; s < duration_states(); ++s) {
    ASSERT_LT(mirror_duration(s), duration_states());
    ASSERT_EQ(mirror_duration(mirror_duration(s)), s);
  }
}

TEST(PairState, IdenticalTestsAreASelfMirroredState) {
  const auto views = random_views(5, 20);
  for (const auto& a : views) {
    const PairStates s = encode(a, a);
    EXPECT_EQ(mirror_failure(s.failure), s.failure);
    EXPECT_EQ(mirror_duration(s.duration), s.duration);
  }
}

TEST(PairState, NewTestsHaveTheirOwnFlags) {
  TestView known;
  known.is_new = false;
  TestView fresh = known;
  fresh.is_new = true;
  EXPECT_NE(encode(known, known).failure, encode(fresh, known).failure);
  EXPECT_NE(encode(fresh, known).failure, encode(known, fresh).failure);
  EXPECT_NE(encode(fresh, known).duration, encode(known, known).duration);
}

TEST(PairState, FailureStateOrdersByFailureOdds) {
  TestView often, rarely;
  often.is_new = rarely.is_new = false;
  often.failure_log_odds = 1.0;
  rarely.failure_log_odds = -2.0;
  EXPECT_NE(encode(often, rarely).failure, encode(rarely, often).failure);
  EXPECT_EQ(encode(often, often).failure, encode(rarely, rarely).failure);  // equal odds: one state
}

TEST(PairState, NewAgainstKnownIsOneBucketWhateverTheOdds) {
  TestView fresh, a, b;
  a.is_new = b.is_new = false;
  a.failure_log_odds = 3.0;
  b.failure_log_odds = -3.0;
  EXPECT_EQ(encode(fresh, a).failure, encode(fresh, b).failure);
}

TEST(PairState, DurationStateSeesWhichIsShorter) {
  TestView fast, slow;
  fast.is_new = slow.is_new = false;
  fast.duration = 1.0;
  slow.duration = 10.0;
  EXPECT_NE(encode(fast, slow).duration, encode(slow, fast).duration);
  EXPECT_EQ(encode(fast, fast).duration, encode(slow, slow).duration);
}

TEST(PairState, ViewOfKnownTestReadsItsHistory) {
  TestHistory h;
  MergedResult r;
  r.test = std::string(1, 'x');
  r.runs = 1;
  r.failed = true;
  r.duration = 4.0;
  h.observe(r, 0);
  const TestView v = TestView::of(&h, 0.1, 7.0);
  EXPECT_FALSE(v.is_new);
  EXPECT_TRUE(v.last_failed);
  EXPECT_EQ(v.failures_last10, 1u);
  EXPECT_DOUBLE_EQ(v.duration, 4.0);
  EXPECT_GT(v.failure_log_odds, std::log(0.1 / 0.9));  // one failure lifts it above the project's rate
}

TEST(PairState, ViewOfUnknownTestUsesColdStart) {
  const TestView v = TestView::of(nullptr, 0.25, 7.0);
  EXPECT_TRUE(v.is_new);
  EXPECT_DOUBLE_EQ(v.duration, 7.0);
  EXPECT_FALSE(v.last_failed);
  EXPECT_NEAR(v.failure_log_odds, std::log(0.25 / 0.75), 1e-12);
}

}  // namespace
}  // namespace qprio::tcp
