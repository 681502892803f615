// Young projects: after three cycles in which the same tests failed every time, those tests are exactly the
// top of the order, however long they take and however short the passing tests are.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <string>
#include <vector>

#include "core/tcp/prioritizer.h"

namespace qprio::tcp {
namespace {

TEST(YoungProject, TestsThatFailedThreeOutOfThreeLeadTheOrder) {
  // 20 tests; t0..t7 fail every cycle with durations spread over 0..5 s; the passing ones take 1..12 ms.
  std::vector<std::string> names;
  for (int i = 0; i < 20; ++i) names.push_back(std::to_string(i).insert(0, 1, 't'));
  auto cycle = [&] {
    std::vector<MergedResult> out;
    for (int i = 0; i < 20; ++i) {
      MergedResult r;
      r.test = names[static_cast<std::size_t>(i)];
      r.attempts = 1;
      r.verdict = i < 8 ? Verdict::failed : Verdict::passed;
      r.duration = i < 8 ? 5.0 * i / 7.0 : 0.001 * (i - 7);
      out.push_back(std::move(r));
    }
    return out;
  };
  Prioritizer p;
  for (int c = 0; c < 3; ++c) p.learn(cycle());
  const auto order = p.rank(names);
  ASSERT_EQ(order.size(), 20u);
  const std::set<std::size_t> head(order.begin(), order.begin() + 8);
  EXPECT_EQ(head, (std::set<std::size_t>{0, 1, 2, 3, 4, 5, 6, 7}));
  // The shuffled input order does not matter either.
  std::vector<std::string> reversed(names.rbegin(), names.rend());
  const auto r = p.rank(reversed);
  for (std::size_t k = 0; k < 8; ++k) EXPECT_GE(r[k], 12u) << "position " << k;
}

}  // namespace
}  // namespace qprio::tcp
