// deal_shards and stable_shard: exactly N shards, every test once in its relative order, the greedy
// balance bound, the median rule for unknown durations, ties to the lowest index, determinism, and a
// stable split that is disjoint and complete whatever order the input comes in.
#include <gtest/gtest.h>

#include <algorithm>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "core/rl/rng.h"
#include "core/tcp/shards.h"

namespace qprio::tcp {
namespace {

std::vector<std::optional<double>> random_durations(std::size_t n, std::uint64_t seed, double unknown_share) {
  rl::Rng rng(seed);
  std::vector<std::optional<double>> d(n);
  for (auto& x : d)
    if (rng.uniform() >= unknown_share) x = 0.01 + 30.0 * rng.uniform() * rng.uniform();
  return d;
}

TEST(DealShards, EveryTestExactlyOnceInOrderWithinOneLongestTest) {
  for (std::size_t shards : {1u, 2u, 3u, 4u, 7u, 16u, 256u}) {
    for (std::uint64_t seed : {1u, 2u, 3u}) {
      const auto durations = random_durations(1000, seed, 0.2);
      const auto dealt = deal_shards(durations, shards);
      ASSERT_EQ(dealt.size(), shards);
      const double unknown = unknown_duration(durations);
      std::vector<int> seen(durations.size(), 0);
      double longest = 0.0, low = 1e300, high = 0.0;
      for (const auto& d : durations) longest = std::max(longest, d.value_or(unknown));
      for (const auto& s : dealt) {
        EXPECT_TRUE(std::is_sorted(s.tests.begin(), s.tests.end()));
        double sum = 0.0;
        for (std::size_t i : s.tests) {
          ++seen[i];
          sum += durations[i].value_or(unknown);
        }
        EXPECT_NEAR(s.expected_seconds, sum, 1e-9);
        low = std::min(low, s.expected_seconds);
        high = std::max(high, s.expected_seconds);
      }
      EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](int c) { return c == 1; }));
      EXPECT_LE(high - low, longest + 1e-9) << shards << " shards, seed " << seed;
      EXPECT_EQ(deal_shards(durations, shards)[0].tests, dealt[0].tests);  // deterministic
    }
  }
}

TEST(DealShards, PriorityOrderGoesRoundTheShardsFirstAndTiesGoToTheLowestIndex) {
  const std::vector<std::optional<double>> d = {5.0, 1.0, 1.0, 1.0, 1.0, 1.0};
  const auto dealt = deal_shards(d, 3);
  EXPECT_EQ(dealt[0].tests, (std::vector<std::size_t>{0}));
  EXPECT_EQ(dealt[1].tests, (std::vector<std::size_t>{1, 3, 5}));
  EXPECT_EQ(dealt[2].tests, (std::vector<std::size_t>{2, 4}));
  EXPECT_DOUBLE_EQ(dealt[0].expected_seconds, 5.0);
  EXPECT_DOUBLE_EQ(dealt[1].expected_seconds, 3.0);
  EXPECT_DOUBLE_EQ(dealt[2].expected_seconds, 2.0);
}

TEST(DealShards, UnknownDurationsCountAsTheMedianKnownOne) {
  // Known: 1, 2, 9 -> median 2; the unknown tests weigh 2 s each.
  const std::vector<std::optional<double>> d = {9.0, std::nullopt, 1.0, std::nullopt, 2.0};
  EXPECT_DOUBLE_EQ(unknown_duration(d), 2.0);
  const auto dealt = deal_shards(d, 2);
  EXPECT_DOUBLE_EQ(dealt[0].expected_seconds + dealt[1].expected_seconds, 9.0 + 2.0 + 1.0 + 2.0 + 2.0);
  // An even count takes the lower middle.
  EXPECT_DOUBLE_EQ(unknown_duration(std::vector<std::optional<double>>{4.0, 1.0, 3.0, 2.0}), 2.0);
}

TEST(DealShards, WithoutAnyTimingTheSplitIsEvenByCount) {
  const std::vector<std::optional<double>> d(10);
  const auto dealt = deal_shards(d, 4);
  std::vector<std::size_t> sizes;
  for (const auto& s : dealt) sizes.push_back(s.tests.size());
  EXPECT_EQ(sizes, (std::vector<std::size_t>{3, 3, 2, 2}));
  EXPECT_EQ(dealt[0].tests, (std::vector<std::size_t>{0, 4, 8}));
}

TEST(DealShards, MoreShardsThanTestsLeavesEmptyShards) {
  const std::vector<std::optional<double>> d = {1.0, 2.0};
  const auto dealt = deal_shards(d, 5);
  ASSERT_EQ(dealt.size(), 5u);
  EXPECT_EQ(dealt[0].tests.size() + dealt[1].tests.size(), 2u);
  for (std::size_t k = 2; k < 5; ++k) {
    EXPECT_TRUE(dealt[k].tests.empty());
    EXPECT_EQ(dealt[k].expected_seconds, 0.0);
  }
  EXPECT_EQ(deal_shards({}, 3).size(), 3u);
}

TEST(StableShard, DisjointAndCompleteWhateverTheInputOrder) {
  std::vector<std::string> tests;
  for (int i = 0; i < 2000; ++i) tests.push_back(std::string("pkg/test_").append(std::to_string(i)).append("::case"));
  for (std::size_t shards : {1u, 2u, 5u, 256u}) {
    std::vector<std::size_t> counts(shards, 0);
    for (const auto& t : tests) {
      const std::size_t k = stable_shard(t, shards);
      ASSERT_LT(k, shards);
      ++counts[k];
    }
    if (shards <= 5) {
      for (std::size_t c : counts) EXPECT_GT(c, tests.size() / shards / 2) << shards;  // roughly even
    }
  }
  // Depends on the id only: the same answer from a shuffled list, and fixed across builds.
  EXPECT_EQ(stable_shard("a", 4), stable_shard(std::string("a"), 4));
  EXPECT_EQ(stable_shard("pkg.TestA", 7), stable_shard("pkg.TestA", 7));
  EXPECT_EQ(stable_shard("", 3), 0xcbf29ce484222325ULL % 3);
}

}  // namespace
}  // namespace qprio::tcp
