// Copies of a Prioritizer share their table of test names until one learns a new name: the copy a cycle is
// learned on must leave the original exactly as it was (its names, ids, histories and orders), ids must stay
// the same across copies, and learning with ids looked up beforehand must equal learning by name.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/rl/rng.h"
#include "core/tcp/prioritizer.h"

namespace qprio::tcp {
namespace {

std::vector<MergedResult> cycle_of(rl::Rng& rng, int first, int count) {
  std::vector<MergedResult> cycle;
  for (int k = first; k < first + count; ++k) {
    MergedResult r;
    r.test = "org.example.T" + std::to_string(k);
    r.verdict = rng.below(7) == 0 ? Verdict::failed : rng.below(9) == 0 ? Verdict::skipped : Verdict::passed;
    r.duration = 0.1 * static_cast<double>(k % 5);
    r.attempts = 1;
    cycle.push_back(std::move(r));
  }
  return cycle;
}

std::vector<std::string> names_of(const std::vector<MergedResult>& cycle) {
  std::vector<std::string> names;
  for (const auto& r : cycle) names.push_back(r.test);
  return names;
}

TEST(PrioritizerCopies, LearningOnACopyLeavesTheOriginalAsItWas) {
  rl::Rng rng(3);
  Prioritizer original;
  for (int c = 0; c < 6; ++c) original.learn(cycle_of(rng, 0, 200));
  const std::vector<MergedResult> next_cycle = cycle_of(rng, 150, 100);  // 50 known, 50 new names
  const std::vector<std::string> names = names_of(next_cycle);
  const std::vector<std::size_t> order_before = original.rank(names);
  const std::size_t histories_before = original.histories();
  const Prioritizer::TestId id_of_t3 = original.id_of("org.example.T3");

  Prioritizer copy = original;
  copy.learn(next_cycle);
  EXPECT_EQ(copy.histories(), histories_before + 50);
  EXPECT_EQ(original.histories(), histories_before);
  EXPECT_EQ(original.id_of("org.example.T249"), Prioritizer::kUnknownTest);
  EXPECT_EQ(original.history("org.example.T249"), nullptr);
  EXPECT_NE(copy.history("org.example.T249"), nullptr);
  EXPECT_EQ(original.rank(names), order_before);
  EXPECT_EQ(copy.id_of("org.example.T3"), id_of_t3);
  EXPECT_EQ(original.history("org.example.T3"), original.history_at(id_of_t3));
  std::size_t seen = 0;
  copy.for_each_history([&](std::string_view name, const TestHistory& h) {
    EXPECT_EQ(copy.history(name), &h);
    ++seen;
  });
  EXPECT_EQ(seen, copy.histories());
}

TEST(PrioritizerCopies, LearningWithIdsEqualsLearningByName) {
  rl::Rng rng_a(8), rng_b(8);
  Prioritizer by_name, by_id;
  for (int c = 0; c < 12; ++c) {
    const auto cycle = cycle_of(rng_a, 10 * c, 300);
    const auto same = cycle_of(rng_b, 10 * c, 300);
    const Prioritizer base = by_id;  // ids from the copy's source, as the daemon looks them up
    std::vector<Prioritizer::TestId> ids;
    for (const auto& r : same) ids.push_back(base.id_of(r.test));
    by_name.learn(cycle);
    by_id.learn(same, ids);
    ASSERT_EQ(by_name.model(), by_id.model()) << c;
    const auto names = names_of(cycle);
    ASSERT_EQ(by_name.rank(names), by_id.rank(names)) << c;
    for (const auto& n : names) ASSERT_EQ(*by_name.history(n), *by_id.history(n));
  }
}

}  // namespace
}  // namespace qprio::tcp
