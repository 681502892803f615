// merge_retries_consuming moves names and features out of the runs instead of copying them; its merged
// cycle must equal merge_retries' on seeded random cycles with retries, skips, flaky marks and features.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/rl/rng.h"
#include "core/tcp/result.h"

namespace qprio::tcp {
namespace {

TEST(MergeRetriesConsuming, EqualsMergeRetries) {
  rl::Rng rng(12);
  const Verdict verdicts[] = {Verdict::passed, Verdict::failed, Verdict::error, Verdict::skipped};
  for (int round = 0; round < 300; ++round) {
    std::vector<TestResult> runs(rng.below(60));
    for (auto& r : runs) {
      r.test = "org.example.Long.Name.Test" + std::to_string(rng.below(25));
      r.verdict = verdicts[rng.below(4)];
      r.duration = 0.5 * static_cast<double>(rng.below(5));
      r.flaky = rng.below(7) == 0;
      for (std::size_t f = rng.below(3); f > 0; --f) r.features.emplace_back("a_long_feature_name_" + std::to_string(rng.below(3)), rng.uniform());
    }
    const std::vector<MergedResult> want = merge_retries(runs);
    const std::vector<MergedResult> got = merge_retries_consuming(std::move(runs));
    ASSERT_EQ(got.size(), want.size());
    for (std::size_t i = 0; i < got.size(); ++i) {
      ASSERT_EQ(got[i].test, want[i].test);
      ASSERT_EQ(got[i].verdict, want[i].verdict);
      ASSERT_EQ(got[i].flaky, want[i].flaky);
      ASSERT_EQ(got[i].attempts, want[i].attempts);
      ASSERT_EQ(got[i].duration, want[i].duration);
      ASSERT_EQ(got[i].features, want[i].features);
    }
  }
}

}  // namespace
}  // namespace qprio::tcp
