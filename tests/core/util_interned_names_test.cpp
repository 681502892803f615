// InternedNames gives each distinct name one dense id in first-interned order and the name back, across
// growth, copies and names that share prefixes, are empty or hold NUL and high bytes; checked against a
// std::map on seeded random names.
#include "core/util/interned_names.h"

#include <gtest/gtest.h>

#include <map>
#include <string>
#include <vector>

#include "core/rl/rng.h"

namespace qprio::util {
namespace {

TEST(InternedNames, DenseIdsInFirstInternedOrder) {
  InternedNames names;
  EXPECT_EQ(names.find("a"), InternedNames::kAbsent);
  EXPECT_EQ(names.intern("a"), 0u);
  EXPECT_EQ(names.intern(""), 1u);
  EXPECT_EQ(names.intern(std::string("a\0b", 3)), 2u);
  EXPECT_EQ(names.intern("a"), 0u);
  EXPECT_EQ(names.size(), 3u);
  EXPECT_EQ(names.name(1), "");
  EXPECT_EQ(names.name(2), std::string("a\0b", 3));
  EXPECT_EQ(names.find(std::string("a\0b", 3)), 2u);
  EXPECT_EQ(names.find("a\0"), 0u);  // a C string: "a"
}

TEST(InternedNames, AgreesWithAMapOnRandomNames) {
  rl::Rng rng(99);
  InternedNames names;
  std::map<std::string, std::uint32_t> reference;
  std::vector<std::string> by_id;
  for (int k = 0; k < 50000; ++k) {
    std::string name = rng.below(2) == 0 ? "org.example.module" : "";
    const std::size_t len = rng.below(9);
    for (std::size_t c = 0; c < len; ++c) name += "ab\0\xff.9"[rng.below(6)];
    if (rng.below(3) == 0) {
      const auto it = reference.find(name);
      ASSERT_EQ(names.find(name), it == reference.end() ? InternedNames::kAbsent : it->second);
      continue;
    }
    const auto [it, added] = reference.emplace(name, static_cast<std::uint32_t>(by_id.size()));
    if (added) by_id.push_back(name);
    ASSERT_EQ(names.intern(name), it->second);
  }
  ASSERT_EQ(names.size(), by_id.size());
  const InternedNames copy = names;
  for (std::uint32_t id = 0; id < by_id.size(); ++id) {
    ASSERT_EQ(names.name(id), by_id[id]);
    ASSERT_EQ(copy.find(by_id[id]), id);
  }
  EXPECT_GT(names.memory_bytes(), 0u);
}

}  // namespace
}  // namespace qprio::util
