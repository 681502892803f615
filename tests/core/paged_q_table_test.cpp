// The shared Q-learning update under both step rules, and the paged table the pairwise agent learns in:
// the sample average kept as exact sums, both actions moved at every visit, the evidence counted per batch,
// pages shared copy-on-write between copies.
#include "core/rl/paged_q_table.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

#include "core/rl/q_update.h"
#include "core/rl/rng.h"

namespace qprio::rl {
namespace {

TEST(QUpdate, ConstantStepIsTheWeightedAverageWithTheTarget) {
  double q = 2.0;
  q_update(q, StepResult{1, -1.0, false}, 0.5, 5.0, ConstantStep{0.25});
  EXPECT_DOUBLE_EQ(q, 0.75 * 2.0 + 0.25 * (-1.0 + 0.5 * 5.0));
  q_update(q, StepResult{1, 10.0, true}, 0.5, 1e9, ConstantStep{0.5});  // terminal: no bootstrap
  EXPECT_DOUBLE_EQ(q, 0.5 * (0.75 * 2.0 + 0.25 * 1.5) + 0.5 * 10.0);
}

// alpha = 1/n, kept as the sum: after n targets the sum over n is the mean the textbook update reaches
// (up to its rounding), and the sum is exactly the targets added in order.
TEST(QUpdate, SampleAverageStepKeepsTheMeanAsAnExactSum) {
  Rng rng(3);
  double sum = 0.0, textbook = 0.0, added = 0.0;
  for (int n = 1; n <= 1000; ++n) {
    const double target = rng.uniform() - 0.3;
    q_update(sum, StepResult{0, target, true}, 0.0, 0.0, SampleAverageStep{});
    textbook += (target - textbook) / n;
    added += target;
    ASSERT_EQ(sum, added) << n;
    ASSERT_NEAR(sum / n, textbook, 1e-12) << n;
  }
}

TEST(PagedQTable, LearnMovesBothActionsAndCountsTheVisit) {
  PagedQTable t(200);
  t.learn(70, -0.5, 0.25);
  t.learn(70, -0.25, 0.75);
  const StateValues& v = t.at(70);
  EXPECT_EQ(v.visits, 2u);
  EXPECT_EQ(v.sum[0], -0.75);
  EXPECT_EQ(v.sum[1], 1.0);
  EXPECT_DOUBLE_EQ(v.q(0), -0.375);
  EXPECT_DOUBLE_EQ(v.q(1), 0.5);
  EXPECT_EQ(v.gain_sum(), 1.75);
  EXPECT_EQ(v.batches, 0u);  // no batch closed: no evidence yet
  EXPECT_EQ(t.at(71), StateValues{});
  EXPECT_EQ(t.at(199).q(1), 0.0);
}

TEST(PagedQTable, ABatchIsOneObservationOfEveryStateItReached) {
  PagedQTable t(300);
  {
    EvidenceBatch batch(t, 8);
    batch.learn(5, 0.0, 1.0);
    batch.learn(5, 0.0, 2.0);   // the same batch: its gains add up before squaring
    batch.learn(260, 1.0, 0.5);
    const std::span<const std::uint32_t> reached = batch.close();
    EXPECT_EQ(std::vector<std::uint32_t>(reached.begin(), reached.end()), (std::vector<std::uint32_t>{5, 260}));
  }
  {
    EvidenceBatch batch(t, 8);
    batch.learn(5, 1.0, 0.0);
    batch.close();
  }
  EXPECT_EQ(t.at(5).batches, 2u);
  EXPECT_EQ(t.at(5).visits, 3u);
  EXPECT_EQ(t.at(5).batch_gain_sq, 3.0 * 3.0 + 1.0 * 1.0);
  EXPECT_EQ(t.at(5).gain_sum(), 2.0);
  EXPECT_EQ(t.at(260).batches, 1u);
  EXPECT_EQ(t.at(260).batch_gain_sq, 0.25);
  std::vector<std::size_t> reached;
  t.for_each_reached([&](std::size_t s, const StateValues&) { reached.push_back(s); });
  EXPECT_EQ(reached, (std::vector<std::size_t>{5, 260}));
}

// A batch abandoned half-way (an exception between learn and close) leaves no gain behind for the next.
TEST(PagedQTable, ABatchNeverClosedLeavesNothingToTheNext) {
  PagedQTable t(100);
  {
    EvidenceBatch abandoned(t, 4);
    abandoned.learn(9, 0.0, 4.0);
  }
  EvidenceBatch batch(t, 4);
  batch.learn(9, 0.0, 1.0);
  batch.close();
  EXPECT_EQ(t.at(9).batch_gain_sq, 1.0);
  EXPECT_EQ(t.at(9).visits, 2u);  // the abandoned visit was learned, only its evidence is lost
}

TEST(PagedQTable, CopiesSharePagesUntilOneWrites) {
  PagedQTable a(1000);
  a.learn(3, 1.0, 2.0);
  a.learn(900, 1.0, 2.0);
  const PagedQTable b = a;
  EXPECT_EQ(a, b);
  a.learn(3, 5.0, 5.0);
  EXPECT_EQ(b.at(3).visits, 1u);  // the copy's page was cloned before the write
  EXPECT_EQ(a.at(3).visits, 2u);
  EXPECT_FALSE(a == b);
  EXPECT_EQ(a.at(900), b.at(900));
  EXPECT_GT(a.writes(), b.writes());
  // An unwritten page equals a page of zeros.
  PagedQTable c(1000), d(1000);
  c.write(500);
  EXPECT_EQ(c, d);
  EXPECT_GT(c.memory_bytes(), d.memory_bytes());
}

}  // namespace
}  // namespace qprio::rl
