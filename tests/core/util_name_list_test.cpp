// NameList holds what a std::vector<std::string> would, through pushes and pops of seeded random names
// (empty ones and arbitrary bytes included), and iterates as a random-access range of string_views.
#include "core/util/name_list.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <string_view>
#include <vector>

#include "core/rl/rng.h"

namespace qprio::util {
namespace {

TEST(NameList, HoldsWhatAVectorOfStringsHolds) {
  rl::Rng rng(11);
  NameList list;
  std::vector<std::string> reference;
  for (int step = 0; step < 20000; ++step) {
    if (!reference.empty() && rng.below(4) == 0) {
      list.pop_back();
      reference.pop_back();
    } else {
      std::string name(rng.below(40), 'x');
      for (char& c : name) c = static_cast<char>(rng.below(256));
      list.push_back(name);
      reference.push_back(std::move(name));
    }
    ASSERT_EQ(list.size(), reference.size());
    if (!reference.empty()) {
      ASSERT_EQ(list.back(), reference.back());
    }
  }
  EXPECT_TRUE(list == reference);
  EXPECT_EQ(list.strings(), reference);
  const std::vector<std::string_view> views = list.views();
  ASSERT_EQ(views.size(), reference.size());
  for (std::size_t i = 0; i < views.size(); ++i) EXPECT_EQ(views[i], reference[i]);
  std::size_t bytes = 0;
  for (const auto& name : reference) bytes += name.size();
  EXPECT_EQ(list.name_bytes(), bytes);
  EXPECT_TRUE(NameList::of(reference) == list);
}

TEST(NameList, EmptyNamesAndEmptyListsAreDistinct) {
  NameList none;
  NameList one_empty;
  one_empty.push_back("");
  EXPECT_TRUE(none.empty());
  EXPECT_EQ(one_empty.size(), 1u);
  EXPECT_EQ(one_empty[0], "");
  EXPECT_FALSE(none == one_empty);
  one_empty.pop_back();
  EXPECT_TRUE(none == one_empty);
}

TEST(NameList, IteratesInOrderAsARandomAccessRange) {
  const NameList list{"b", "a", "c", "a"};
  std::vector<std::string_view> seen(list.begin(), list.end());
  EXPECT_EQ(seen, (std::vector<std::string_view>{"b", "a", "c", "a"}));
  EXPECT_EQ(list.end() - list.begin(), 4);
  EXPECT_EQ(*(list.begin() + 2), "c");
  EXPECT_EQ(std::count(list.begin(), list.end(), std::string_view("a")), 2);
  EXPECT_FALSE(list == (std::vector<std::string>{"b", "a", "c"}));
  EXPECT_TRUE(list == (std::vector<std::string>{"b", "a", "c", "a"}));
}

TEST(NameList, ClearEmptiesItForReuse) {
  NameList list{"one", "two"};
  list.clear();
  EXPECT_TRUE(list.empty());
  EXPECT_EQ(list.name_bytes(), 0u);
  list.push_back("three");
  EXPECT_EQ(list[0], "three");
}

}  // namespace
}  // namespace qprio::util
