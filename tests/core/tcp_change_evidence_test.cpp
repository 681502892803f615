// ChangeEvidence: counting, decay per change of a key, bounds, and its blob (round trip and every
// failure to decode).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/tcp/byte_codec.h"
#include "core/tcp/change_evidence.h"

namespace qprio::tcp {
namespace {

ChangeEvidence learned() {
  ChangeEvidence e;
  e.learn(ChangeSet({"src/a.c", "src/b.c"}), std::vector<std::uint32_t>{3, 1});
  e.learn(ChangeSet({"src/a.c"}), std::vector<std::uint32_t>{});
  e.learn(ChangeSet({"lib/z.c"}), std::vector<std::uint32_t>{1});
  return e;
}

TEST(ChangeEvidence, CountsFailuresOfTheChangesOfEachKey) {
  const ChangeEvidence e = learned();
  EXPECT_EQ(e.cycles(), 3u);
  const auto a = e.rate("src/a.c", 3);
  EXPECT_EQ(a.failures, 1u);
  EXPECT_EQ(a.changes, 2u);
  // Decayed: the failure one change of src/a.c ago weighs 0.95, the two changes 0.95 + 1.
  EXPECT_NEAR(a.failed, 0.95, 1e-12);
  EXPECT_NEAR(a.changed, 1.95, 1e-12);
  EXPECT_NEAR(a.value(), 0.95 / 2.95, 1e-12);
  EXPECT_EQ(e.rate("src/", 1).failures, 1u);
  EXPECT_EQ(e.rate("lib/z.c", 3).failures, 0u);
  EXPECT_EQ(e.rate("never/seen", 3).changed, 0.0);
}

TEST(ChangeEvidence, DecayCountsChangesOfTheKeyNotCycles) {
  ChangeEvidence e;
  e.learn(ChangeSet({"rare.c"}), std::vector<std::uint32_t>{0});
  for (int i = 0; i < 50; ++i) e.learn(ChangeSet({"busy.c"}), std::vector<std::uint32_t>{});
  EXPECT_NEAR(e.rate("rare.c", 0).value(), 0.5, 1e-12);
}

TEST(ChangeEvidence, AChangeWithoutKeysTeachesNothing) {
  ChangeEvidence e;
  e.learn(ChangeSet{}, std::vector<std::uint32_t>{1});
  EXPECT_TRUE(e.empty());
  EXPECT_EQ(e.cycles(), 0u);
}

TEST(ChangeEvidence, BlobRoundTrips) {
  const ChangeEvidence e = learned();
  const ChangeEvidence back = ChangeEvidence::from_bytes(e.to_bytes());
  EXPECT_EQ(back, e);
  EXPECT_EQ(back.links(), e.links());
  EXPECT_EQ(ChangeEvidence::from_bytes(ChangeEvidence{}.to_bytes()), ChangeEvidence{});
}

TEST(ChangeEvidence, TruncatedBlobIsRefused) {
  std::vector<std::uint8_t> bytes = learned().to_bytes();
  bytes.resize(bytes.size() - 3);
  EXPECT_THROW(ChangeEvidence::from_bytes(bytes), DecodeError);
}

TEST(ChangeEvidence, CorruptBlobIsRefusedByItsChecksum) {
  std::vector<std::uint8_t> bytes = learned().to_bytes();
  bytes.back() ^= 0x40;
  try {
    ChangeEvidence::from_bytes(bytes);
    FAIL();
  } catch (const DecodeError& e) {
    EXPECT_EQ(e.kind(), DecodeError::Kind::corrupt);
  }
}

TEST(ChangeEvidence, ForeignBlobIsRefusedByItsMagic) {
  std::vector<std::uint8_t> bytes = learned().to_bytes();
  bytes[0] = 'X';
  try {
    ChangeEvidence::from_bytes(bytes);
    FAIL();
  } catch (const DecodeError& e) {
    EXPECT_EQ(e.kind(), DecodeError::Kind::bad_magic);
  }
}

TEST(ChangeEvidence, OtherVersionIsRefused) {
  std::vector<std::uint8_t> bytes = learned().to_bytes();
  bytes[4] = 99;
  try {
    ChangeEvidence::from_bytes(bytes);
    FAIL();
  } catch (const DecodeError& e) {
    EXPECT_EQ(e.kind(), DecodeError::Kind::wrong_version);
  }
}

TEST(ChangeEvidence, StaysWithinItsBoundsDroppingTheLeastUsefulLinks) {
  ChangeEvidence e;
  // One key, far more failing tests than links allowed: a strong link (test 0, failing every time) stays.
  std::vector<std::uint32_t> failing;
  const std::uint32_t per_cycle = 50'000;
  for (std::uint32_t c = 0; c < 25; ++c) {
    failing.assign(1, 0);
    for (std::uint32_t t = 0; t < per_cycle; ++t) failing.push_back(1 + c * per_cycle + t);
    e.learn(ChangeSet({"hot.c"}), failing);
    ASSERT_LE(e.links(), ChangeEvidence::kMaxLinks);
  }
  EXPECT_EQ(e.rate("hot.c", 0).failures, 25u);
  EXPECT_LE(e.links(), ChangeEvidence::kMaxLinks);
  EXPECT_GT(e.links(), ChangeEvidence::kMaxLinks / 2);
  EXPECT_LT(e.memory_bytes(), std::size_t{64} << 20);
}

}  // namespace
}  // namespace qprio::tcp
