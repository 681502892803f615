// Retry merging and verdict names (core/tcp/result.h).
#include "core/tcp/result.h"

#include <gtest/gtest.h>

#include <vector>

namespace qprio::tcp {
namespace {

TestResult run(std::string name, Verdict v, double duration = 0.0, FeatureList features = {}) {
  return TestResult{std::move(name), v, duration, std::move(features), false, {}};
}

TEST(Verdict, NamesRoundTrip) {
  for (Verdict v : {Verdict::passed, Verdict::failed, Verdict::error, Verdict::skipped})
    EXPECT_EQ(parse_verdict(to_string(v)), v);
}

TEST(Verdict, UnknownWordsAreRejected) {
  EXPECT_FALSE(parse_verdict("").has_value());
  EXPECT_FALSE(parse_verdict("pass").has_value());
  EXPECT_FALSE(parse_verdict("FAILED").has_value());
  EXPECT_FALSE(parse_verdict("passed ").has_value());
}

TEST(Verdict, ErrorCountsAsFailure) {
  EXPECT_TRUE(is_failure(Verdict::error));
  EXPECT_TRUE(is_failure(Verdict::failed));
  EXPECT_FALSE(is_failure(Verdict::passed));
  EXPECT_FALSE(is_failure(Verdict::skipped));
}

TEST(MergeRetries, EmptyInputGivesEmptyCycle) { EXPECT_TRUE(merge_retries({}).empty()); }

TEST(MergeRetries, SingleRunsPassThroughInOrder) {
  const std::vector in{run("b", Verdict::passed, 1.5), run("a", Verdict::failed, 2.0), run("c", Verdict::skipped)};
  const auto out = merge_retries(in);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].test, "b");
  EXPECT_FALSE(out[0].failed());
  EXPECT_FALSE(out[0].skipped());
  EXPECT_EQ(out[0].attempts, 1u);
  EXPECT_DOUBLE_EQ(out[0].duration, 1.5);
  EXPECT_EQ(out[1].test, "a");
  EXPECT_TRUE(out[1].failed());
  EXPECT_FALSE(out[1].flaky);
  EXPECT_EQ(out[2].test, "c");
  EXPECT_TRUE(out[2].skipped());
  EXPECT_FALSE(out[2].failed());
}

TEST(MergeRetries, OneEntryPerNameInOrderOfFirstAppearance) {
  const std::vector in{run("b", Verdict::passed), run("a", Verdict::passed), run("b", Verdict::passed),
                       run("c", Verdict::passed), run("a", Verdict::passed)};
  const auto out = merge_retries(in);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].test, "b");
  EXPECT_EQ(out[1].test, "a");
  EXPECT_EQ(out[2].test, "c");
  EXPECT_EQ(out[0].attempts, 2u);
  EXPECT_EQ(out[1].attempts, 2u);
  EXPECT_EQ(out[2].attempts, 1u);
}

TEST(MergeRetries, FailedIfAnyRunFailedAndDurationsAdd) {
  const auto out = merge_retries(std::vector{run("t", Verdict::passed, 1.0), run("t", Verdict::failed, 2.5),
                                             run("t", Verdict::passed, 0.5)});
  ASSERT_EQ(out.size(), 1u);
  EXPECT_TRUE(out[0].failed());
  EXPECT_TRUE(out[0].flaky);
  EXPECT_EQ(out[0].attempts, 3u);
  EXPECT_DOUBLE_EQ(out[0].duration, 4.0);
}

TEST(MergeRetries, ErrorRunMakesTheTestFailed) {
  const auto out = merge_retries(std::vector{run("t", Verdict::error, 1.0), run("t", Verdict::passed, 1.0)});
  EXPECT_TRUE(out[0].failed());
  EXPECT_TRUE(out[0].flaky);
}

TEST(MergeRetries, AgreeingRunsAreNotFlaky) {
  const auto fails = merge_retries(std::vector{run("t", Verdict::failed), run("t", Verdict::error)});
  EXPECT_TRUE(fails[0].failed());
  EXPECT_FALSE(fails[0].flaky);
  const auto passes = merge_retries(std::vector{run("t", Verdict::passed), run("t", Verdict::passed)});
  EXPECT_FALSE(passes[0].failed());
  EXPECT_FALSE(passes[0].flaky);
}

TEST(MergeRetries, SinglePassedRunMarkedFlakyStaysPassedAndFlaky) {
  TestResult marked = run("t", Verdict::passed, 1.25);
  marked.flaky = true;
  const auto out = merge_retries(std::vector{marked, run("u", Verdict::passed, 1.0)});
  ASSERT_EQ(out.size(), 2u);
  EXPECT_FALSE(out[0].failed());
  EXPECT_FALSE(out[0].skipped());
  EXPECT_TRUE(out[0].flaky);
  EXPECT_EQ(out[0].attempts, 1u);
  EXPECT_DOUBLE_EQ(out[0].duration, 1.25);
  EXPECT_FALSE(out[1].flaky);
}

TEST(MergeRetries, FlakyMarkOnAnyRunMarksTheMergedTest) {
  TestResult second = run("t", Verdict::passed, 1.0);
  second.flaky = true;
  const auto out = merge_retries(std::vector{run("t", Verdict::passed, 1.0), second});
  ASSERT_EQ(out.size(), 1u);
  EXPECT_FALSE(out[0].failed());
  EXPECT_TRUE(out[0].flaky);
  EXPECT_EQ(out[0].attempts, 2u);
}

TEST(MergeRetries, SkippedOnlyWhenEveryRunSkipped) {
  const auto all = merge_retries(std::vector{run("t", Verdict::skipped, 0.1), run("t", Verdict::skipped, 0.2)});
  EXPECT_TRUE(all[0].skipped());
  EXPECT_FALSE(all[0].failed());
  EXPECT_FALSE(all[0].flaky);
  EXPECT_NEAR(all[0].duration, 0.3, 1e-12);

  const auto passed = merge_retries(std::vector{run("t", Verdict::skipped), run("t", Verdict::passed, 1.0)});
  EXPECT_FALSE(passed[0].skipped());
  EXPECT_FALSE(passed[0].failed());
  EXPECT_FALSE(passed[0].flaky);  // a skip is no disagreement about the outcome

  const auto failed = merge_retries(std::vector{run("t", Verdict::failed), run("t", Verdict::skipped)});
  EXPECT_FALSE(failed[0].skipped());
  EXPECT_TRUE(failed[0].failed());
  EXPECT_FALSE(failed[0].flaky);
}

TEST(MergeRetries, FeaturesKeepTheirLastValueAndFirstPosition) {
  const auto out = merge_retries(std::vector{run("t", Verdict::passed, 0, {{"x", 1}, {"y", 2}}),
                                             run("t", Verdict::passed, 0, {{"z", 9}, {"x", 5}})});
  ASSERT_EQ(out[0].features.size(), 3u);
  EXPECT_EQ(out[0].features[0], (std::pair<std::string, double>{"x", 5}));
  EXPECT_EQ(out[0].features[1], (std::pair<std::string, double>{"y", 2}));
  EXPECT_EQ(out[0].features[2], (std::pair<std::string, double>{"z", 9}));
}

}  // namespace
}  // namespace qprio::tcp
