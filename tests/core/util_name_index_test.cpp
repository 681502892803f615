// NameIndex answers as a map from name to first position would, also across its growth from a small
// start, on seeded random names with many repeats.
#include "core/util/name_index.h"

#include <gtest/gtest.h>

#include <string>
#include <unordered_map>
#include <vector>

#include "core/rl/rng.h"

namespace qprio::util {
namespace {

TEST(NameIndex, FirstPositionOfEachNameAsAMapGivesIt) {
  rl::Rng rng(5);
  for (const std::size_t expected : {0u, 1u, 100u, 50000u}) {
    std::vector<std::string> distinct;
    NameIndex index(expected, [&](std::uint32_t k) -> std::string_view { return distinct[k]; });
    std::unordered_map<std::string, std::uint32_t> reference;
    for (int k = 0; k < 30000; ++k) {
      std::string name = "org.example.T" + std::to_string(rng.below(12000));
      if (rng.below(50) == 0) name.clear();  // the empty name is a name too
      const auto want = reference.try_emplace(name, static_cast<std::uint32_t>(distinct.size())).first->second;
      const auto got = index.find_or_add(name, static_cast<std::uint32_t>(distinct.size()));
      ASSERT_EQ(got, want) << name;
      if (got == distinct.size()) distinct.push_back(std::move(name));
    }
    EXPECT_EQ(distinct.size(), reference.size());
  }
}

}  // namespace
}  // namespace qprio::util
