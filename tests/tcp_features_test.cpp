#include "core/tcp/features.h"

#include <gtest/gtest.h>

#include "core/tcp/byte_codec.h"

namespace qprio::tcp {
namespace {

MergedResult run(bool failed, double duration, FeatureList features = {}) {
  MergedResult r;
  r.test = std::string(1, 't');
  r.verdict = failed ? Verdict::failed : Verdict::passed;
  r.runs = 1;
  r.duration = duration;
  r.features = std::move(features);
  return r;
}

TEST(TestHistory, CountsVerdictsWindowsAndFlips) {
  TestHistory h;
  const bool verdicts[] = {false, true, true, false, true};
  for (std::uint64_t c = 0; c < 5; ++c) h.observe(run(verdicts[c], 1.0), c + 10);
  EXPECT_EQ(h.runs, 5u);
  EXPECT_EQ(h.failures, 3u);
  EXPECT_TRUE(h.last_failed());
  EXPECT_EQ(h.failures_in_last(1), 1u);
  EXPECT_EQ(h.failures_in_last(3), 2u);  // T F T (newest first)
  EXPECT_EQ(h.failures_in_last(10), 3u);
  EXPECT_EQ(h.flips, 3u);
  EXPECT_DOUBLE_EQ(h.flip_rate(), 3.0 / 4.0);
  EXPECT_EQ(h.streak, 1u);
  EXPECT_EQ(h.first_cycle, 10u);
  EXPECT_EQ(h.age(20), 10u);
  EXPECT_EQ(h.runs_since_failure(), 1u);
  EXPECT_EQ(h.cycles_since_failure(20), 6u);
}

TEST(TestHistory, NeverFailedHasNoFailureRecency) {
  TestHistory h;
  h.observe(run(false, 2.0), 0);
  h.observe(run(false, 2.0), 1);
  EXPECT_FALSE(h.last_failed());
  EXPECT_FALSE(h.runs_since_failure().has_value());
  EXPECT_FALSE(h.cycles_since_failure(5).has_value());
  EXPECT_EQ(h.streak, 2u);
  EXPECT_LT(h.failure_rate(0.2, 1.0), 0.2);
}

TEST(TestHistory, DurationsLastEwmaAndMedianOfThree) {
  TestHistory h;
  h.observe(run(false, 10.0), 0);
  EXPECT_DOUBLE_EQ(h.median_recent_duration(), 10.0);
  EXPECT_DOUBLE_EQ(h.ewma_duration, 10.0);
  h.observe(run(false, 20.0), 1);
  EXPECT_DOUBLE_EQ(h.median_recent_duration(), 15.0);
  EXPECT_DOUBLE_EQ(h.ewma_duration, 0.3 * 20.0 + 0.7 * 10.0);
  h.observe(run(false, 1000.0), 2);
  EXPECT_DOUBLE_EQ(h.median_recent_duration(), 20.0);  // one outlier does not move it
  h.observe(run(false, 30.0), 3);                      // ring now holds 1000, 20, 30
  EXPECT_DOUBLE_EQ(h.median_recent_duration(), 30.0);
  EXPECT_DOUBLE_EQ(h.last_duration, 30.0);
}

TEST(TestHistory, SkippedRunsRefreshFeaturesOnly) {
  TestHistory h;
  h.observe(run(true, 1.0, {{"loc", 10.0}}), 0);
  MergedResult skipped = run(false, 0.0, {{"loc", 12.0}, {"cc", 3.0}});
  skipped.verdict = Verdict::skipped;
  h.observe(skipped, 1);
  EXPECT_EQ(h.runs, 1u);
  EXPECT_EQ(h.skips, 1u);
  EXPECT_TRUE(h.last_failed());
  EXPECT_EQ(h.feature("loc"), 12.0);
  EXPECT_EQ(h.feature("cc"), 3.0);
  EXPECT_FALSE(h.feature("other").has_value());
}

TEST(TestHistory, BitHistoryKeepsOnlySixtyFourRuns) {
  TestHistory h;
  h.observe(run(true, 1.0), 0);
  for (std::uint64_t c = 1; c <= 64; ++c) h.observe(run(false, 1.0), c);
  EXPECT_EQ(h.failures_in_last(64), 0u);
  EXPECT_EQ(h.failures, 1u);
  EXPECT_EQ(h.runs_since_failure(), 65u);
}

TEST(TestHistory, BytesRoundTrip) {
  TestHistory h;
  h.observe(run(true, 1.5, {{"loc", 10.0}}), 3);
  h.observe(run(false, 2.5), 4);
  MergedResult flaky = run(true, 4.0);
  flaky.flaky = true;
  h.observe(flaky, 7);
  EXPECT_EQ(TestHistory::from_bytes(h.to_bytes()), h);
  EXPECT_EQ(TestHistory::from_bytes(TestHistory{}.to_bytes()), TestHistory{});
}

TEST(TestHistory, TruncatedBytesAreATypedError) {
  TestHistory h;
  h.observe(run(true, 1.5, {{"loc", 10.0}}), 3);
  const auto bytes = h.to_bytes();
  for (std::size_t n = 0; n < bytes.size(); ++n) {
    try {
      TestHistory::from_bytes(std::span(bytes).first(n));
      FAIL() << "accepted a blob cut at " << n;
    } catch (const DecodeError& e) {
      EXPECT_EQ(e.kind(), DecodeError::Kind::truncated);
    }
  }
}

TEST(TestHistory, WrongVersionIsATypedError) {
  auto bytes = TestHistory{}.to_bytes();
  bytes[0] = 99;
  try {
    TestHistory::from_bytes(bytes);
    FAIL();
  } catch (const DecodeError& e) {
    EXPECT_EQ(e.kind(), DecodeError::Kind::wrong_version);
  }
}

TEST(TestHistory, InconsistentCountersAreCorrupt) {
  TestHistory h;
  h.observe(run(false, 1.0), 0);
  h.failures = 5;  // more failures than runs
  try {
    TestHistory::from_bytes(h.to_bytes());
    FAIL();
  } catch (const DecodeError& e) {
    EXPECT_EQ(e.kind(), DecodeError::Kind::corrupt);
  }
}


TEST(TestHistory, FlakyFailuresCountFailuresWhoseRerunsDisagreed) {
  TestHistory h;
  MergedResult flaky_fail = run(true, 1.0);
  flaky_fail.flaky = true;
  MergedResult flaky_pass = run(false, 1.0);
  flaky_pass.flaky = true;
  h.observe(flaky_fail, 0);
  h.observe(run(true, 1.0), 1);
  h.observe(flaky_pass, 2);
  EXPECT_EQ(h.failures, 2u);
  EXPECT_EQ(h.flaky_runs, 2u);
  EXPECT_EQ(h.flaky_failures, 1u);
  EXPECT_EQ(h.real_failures(), 1u);
  EXPECT_EQ(TestHistory::from_bytes(h.to_bytes()), h);
}

TEST(TestHistory, VersionOneBlobsStillReadWithoutFlakyFailures) {
  TestHistory h;
  MergedResult flaky_fail = run(true, 2.0, {{"loc", 3.0}});
  flaky_fail.flaky = true;
  h.observe(flaky_fail, 4);
  h.observe(run(false, 1.0), 5);
  // A version 1 blob is the version 2 one without the flaky_failures word (bytes 17..20).
  auto bytes = h.to_bytes();
  ASSERT_EQ(bytes[0], 2);
  bytes[0] = 1;
  bytes.erase(bytes.begin() + 17, bytes.begin() + 21);
  const TestHistory old = TestHistory::from_bytes(bytes);
  TestHistory expected = h;
  expected.flaky_failures = 0;
  EXPECT_EQ(old, expected);
}

TEST(TestHistory, MoreFlakyFailuresThanFailuresIsCorrupt) {
  TestHistory h;
  h.observe(run(true, 1.0), 0);
  h.flaky_failures = 1;  // flaky_runs is 0
  EXPECT_THROW(TestHistory::from_bytes(h.to_bytes()), DecodeError);
}

}  // namespace
}  // namespace qprio::tcp
