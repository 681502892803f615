#include "core/tcp/pair_state.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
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
    v.flaky = rng.below(3) == 0;
    v.failures_last10 = static_cast<std::uint8_t>(rng.below(11));
    v.rule.runs_since_failure = rng.below(3) == 0 ? RuleKey::kNeverFailed : static_cast<std::uint32_t>(1 + rng.below(60));
    v.rule.expected_duration = rng.below(5) == 0 ? 0.0 : rng.uniform() * 100.0;
    v.eps = 0.01;
    v.smith_p = rng.uniform();
    v.smith = v.smith_p / (v.rule.expected_duration + v.eps);
    v.finish();
    views.push_back(v);
  }
  return views;
}

TEST(PairState, MirrorOfPairIsStateOfSwappedPair) {
  const auto views = random_views(3, 60);
  for (const auto& a : views)
    for (const auto& b : views) ASSERT_EQ(encode(b, a), mirror(encode(a, b)));
}

TEST(PairState, MirrorIsAnInvolutionWithinTheTable) {
  for (std::uint32_t s = 0; s < pair_states(); ++s) {
    ASSERT_LT(mirror(s), pair_states());
    ASSERT_EQ(mirror(mirror(s)), s);
  }
}

TEST(PairState, IdenticalTestsAreASelfMirroredState) {
  for (const auto& a : random_views(5, 20)) EXPECT_EQ(mirror(encode(a, a)), encode(a, a));
}

TEST(PairState, RecencyNewnessAndFlakinessAreSeen) {
  TestView known;
  known.is_new = false;
  known.rule.runs_since_failure = 1;
  known.smith = known.smith_p = 0.5;
  TestView other = known;
  other.rule.runs_since_failure = 12;
  EXPECT_NE(category(known), category(other));
  other = known;
  other.is_new = true;
  EXPECT_NE(category(known), category(other));
  other = known;
  other.flaky = true;
  EXPECT_NE(category(known), category(other));
  other = known;
  other.rule.runs_since_failure = RuleKey::kNeverFailed;
  EXPECT_NE(category(known), category(other));
  EXPECT_LT(category(known), categories());
}

TEST(PairState, DurationRatioIsBucketed) {
  TestView fast, slow;
  fast.eps = slow.eps = 0.01;
  fast.smith = slow.smith = 1.0;
  fast.rule.expected_duration = 0.1;
  slow.rule.expected_duration = 10.0;
  fast.finish();
  slow.finish();
  EXPECT_NE(encode(fast, slow), encode(slow, fast));
  EXPECT_EQ(encode(fast, fast), encode(slow, slow));
}

TEST(PairState, ViewOfKnownTestReadsItsHistory) {
  TestHistory h;
  MergedResult r;
  r.test = "x";
  r.attempts = 1;
  r.verdict = Verdict::failed;
  r.duration = 4.0;
  h.observe(r, 0);
  const TestView v = TestView::of(&h, 4.0, 0.02, "x");
  EXPECT_FALSE(v.is_new);
  EXPECT_EQ(v.rule.runs_since_failure, 1u);
  EXPECT_EQ(v.failures_last10, 1u);
  EXPECT_DOUBLE_EQ(v.rule.expected_duration, 4.0);
  EXPECT_DOUBLE_EQ(v.smith_p, 1.5 / 2.0);
  EXPECT_DOUBLE_EQ(v.smith, 0.75 / 4.02);
  EXPECT_EQ(v.rule.name, "x");
}

TEST(PairState, ViewOfUnknownTestUsesColdStart) {
  const TestView v = TestView::of(nullptr, 7.0, 0.1, "y");
  EXPECT_TRUE(v.is_new);
  EXPECT_DOUBLE_EQ(v.rule.expected_duration, 7.0);
  EXPECT_EQ(v.rule.runs_since_failure, RuleKey::kNeverFailed);
  EXPECT_DOUBLE_EQ(v.smith_p, 0.5);
}

}  // namespace
}  // namespace qprio::tcp
