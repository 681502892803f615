#include "core/tcp/test_history.h"

#include <gtest/gtest.h>

#include <cstddef>
#include <optional>
#include <vector>

#include "core/tcp/byte_codec.h"

namespace qprio::tcp {
namespace {

MergedResult run(bool failed, double duration, FeatureList features = {}) {
  MergedResult r;
  r.test = std::string(1, 't');
  r.verdict = failed ? Verdict::failed : Verdict::passed;
  r.attempts = 1;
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

// Byte offsets in a version 3 blob: the flaky_failures word, and the version 3 fields (fault_bits, the
// flag and word of last_fault_run, decayed_faults, the flag and word of last_result_cycle) between the
// recent durations and the feature count.
constexpr std::ptrdiff_t kFlakyFailuresAt = 17, kFaultFieldsAt = 123, kFaultFieldsBytes = 8 + 1 + 4 + 8 + 1 + 8;

// A version 4 blob: today's without the trailing errors word.
std::vector<std::uint8_t> as_version_four(const TestHistory& h) {
  auto bytes = h.to_bytes();
  EXPECT_EQ(bytes[0], 5);
  bytes[0] = 4;
  bytes.resize(bytes.size() - 4);
  return bytes;
}

// A version 3 blob: version 4's without the trailing file (its length word and bytes).
std::vector<std::uint8_t> as_version_three(const TestHistory& h) {
  auto bytes = as_version_four(h);
  bytes[0] = 3;
  bytes.resize(bytes.size() - 4 - h.file.size());
  return bytes;
}

std::vector<std::uint8_t> as_older_version(const TestHistory& h, std::uint8_t version) {
  auto bytes = as_version_three(h);
  bytes[0] = version;
  bytes.erase(bytes.begin() + kFaultFieldsAt, bytes.begin() + kFaultFieldsAt + kFaultFieldsBytes);
  if (version == 1) bytes.erase(bytes.begin() + kFlakyFailuresAt, bytes.begin() + kFlakyFailuresAt + 4);
  return bytes;
}

// What an older blob knew: every failure counted as a fault, and the last result was the last run.
TestHistory with_failures_as_faults(TestHistory h) {
  h.last_result_cycle = h.runs > 0 ? std::optional<std::uint64_t>(h.last_cycle) : std::nullopt;
  h.fault_bits = h.verdict_bits;
  h.decayed_faults = h.decayed_failures;
  h.last_fault_run = h.last_failure_run;
  return h;
}

TestHistory history_with_a_flaky_failure() {
  TestHistory h;
  MergedResult flaky_fail = run(true, 2.0, {{"loc", 3.0}});
  flaky_fail.flaky = true;
  h.observe(flaky_fail, 4);
  h.observe(run(false, 1.0), 5);
  return h;
}

TEST(TestHistory, KeepsTheLatestFileAResultNamed) {
  TestHistory h;
  MergedResult r = run(true, 1.0);
  r.file = "tests/test_a.py";
  h.observe(r, 0);
  h.observe(run(false, 1.0), 1);  // a result that names no file keeps the known one
  EXPECT_EQ(h.file, "tests/test_a.py");
  EXPECT_EQ(TestHistory::from_bytes(h.to_bytes()), h);
}

TEST(TestHistory, CountsErrorsApartFromFailures) {
  TestHistory h;
  MergedResult error = run(true, 1.0);
  error.verdict = Verdict::error;
  h.observe(error, 0);
  EXPECT_TRUE(h.only_errored());
  h.observe(run(true, 1.0), 1);  // a real failure: no longer only errored
  EXPECT_EQ(h.errors, 1u);
  EXPECT_EQ(h.failures, 2u);
  EXPECT_FALSE(h.only_errored());
  EXPECT_EQ(TestHistory::from_bytes(h.to_bytes()), h);
}

TEST(TestHistory, VersionFourBlobsReadWithoutErrors) {
  TestHistory h;
  MergedResult error = run(true, 1.0);
  error.verdict = Verdict::error;
  h.observe(error, 0);
  h.file = "tests/test_broken.py";
  TestHistory expected = h;
  expected.errors = 0;  // unknown: counts as a test that failed, not as a collection error
  EXPECT_EQ(TestHistory::from_bytes(as_version_four(h)), expected);
  EXPECT_FALSE(expected.only_errored());
}

TEST(TestHistory, MoreErrorsThanFailuresIsCorrupt) {
  TestHistory h;
  h.observe(run(false, 1.0), 0);
  h.errors = 1;
  EXPECT_THROW(TestHistory::from_bytes(h.to_bytes()), DecodeError);
}

TEST(TestHistory, VersionThreeBlobsReadWithoutAFile) {
  TestHistory h = history_with_a_flaky_failure();
  h.file = "src/x_test.go";
  TestHistory expected = h;
  expected.file.clear();
  EXPECT_EQ(TestHistory::from_bytes(as_version_three(h)), expected);
}

TEST(TestHistory, AFlakyFailureIsRecordedButIsNoFault) {
  const TestHistory h = history_with_a_flaky_failure();
  EXPECT_EQ(h.failures, 1u);
  EXPECT_EQ(h.runs_since_failure(), 2u);
  EXPECT_EQ(h.fault_bits, 0u);
  EXPECT_EQ(h.decayed_faults, 0.0);
  EXPECT_FALSE(h.runs_since_fault().has_value());
  TestHistory real = h;
  real.observe(run(true, 1.0), 6);
  EXPECT_TRUE(real.last_run_faulted());
  EXPECT_EQ(real.faults_in_last(10), 1u);
  EXPECT_EQ(real.failures_in_last(10), 2u);
  EXPECT_EQ(real.runs_since_fault(), 1u);
  EXPECT_GT(real.fault_rate(0.5, 1.0), h.fault_rate(0.5, 1.0));
  EXPECT_EQ(TestHistory::from_bytes(real.to_bytes()), real);
}

TEST(TestHistory, VersionOneBlobsStillReadWithoutFlakyFailures) {
  const TestHistory h = history_with_a_flaky_failure();
  TestHistory expected = with_failures_as_faults(h);
  expected.flaky_failures = 0;
  EXPECT_EQ(TestHistory::from_bytes(as_older_version(h, 1)), expected);
}

TEST(TestHistory, VersionTwoBlobsCountTheirFlakyFailuresAsFaults) {
  const TestHistory h = history_with_a_flaky_failure();
  EXPECT_EQ(TestHistory::from_bytes(as_older_version(h, 2)), with_failures_as_faults(h));
}

TEST(TestHistory, TheLastResultCountsSkips) {
  TestHistory h;
  EXPECT_FALSE(h.last_result_cycle.has_value());
  h.observe(run(false, 1.0), 3);
  EXPECT_EQ(h.last_result_cycle, 3u);
  MergedResult skipped;
  skipped.test = "t";
  skipped.verdict = Verdict::skipped;
  h.observe(skipped, 7);
  EXPECT_EQ(h.last_cycle, 3u);
  EXPECT_EQ(h.last_result_cycle, 7u);
  EXPECT_EQ(TestHistory::from_bytes(h.to_bytes()), h);
  // A version 2 blob knows only the last run.
  TestHistory old = h;
  old.last_result_cycle = 3;
  EXPECT_EQ(TestHistory::from_bytes(as_older_version(h, 2)), old);
}

TEST(TestHistory, AnOlderBlobOfATestThatWasOnlySkippedReadsAndReencodes) {
  TestHistory h;
  MergedResult skipped;
  skipped.test = "t";
  skipped.verdict = Verdict::skipped;
  h.observe(skipped, 2);
  TestHistory old = h;
  old.last_result_cycle.reset();  // a version 2 blob never knew when a test that never ran was skipped
  const TestHistory read = TestHistory::from_bytes(as_older_version(h, 2));
  EXPECT_EQ(read, old);
  EXPECT_EQ(TestHistory::from_bytes(read.to_bytes()), old);
}

TEST(TestHistory, ALastResultBeforeTheLastRunIsCorrupt) {
  TestHistory h;
  h.observe(run(false, 1.0), 5);
  h.last_result_cycle = 4;
  EXPECT_THROW(TestHistory::from_bytes(h.to_bytes()), DecodeError);
  h.last_result_cycle.reset();
  EXPECT_THROW(TestHistory::from_bytes(h.to_bytes()), DecodeError);
}

TEST(TestHistory, AFaultThatIsNoFailureIsCorrupt) {
  TestHistory h;
  h.observe(run(false, 1.0), 0);
  h.fault_bits = 1;
  EXPECT_THROW(TestHistory::from_bytes(h.to_bytes()), DecodeError);
  TestHistory no_failure;
  no_failure.observe(run(false, 1.0), 0);
  no_failure.last_fault_run = 1;
  EXPECT_THROW(TestHistory::from_bytes(no_failure.to_bytes()), DecodeError);
}

TEST(TestHistory, MoreFlakyFailuresThanFailuresIsCorrupt) {
  TestHistory h;
  h.observe(run(true, 1.0), 0);
  h.flaky_failures = 1;  // flaky_runs is 0
  EXPECT_THROW(TestHistory::from_bytes(h.to_bytes()), DecodeError);
}

}  // namespace
}  // namespace qprio::tcp
