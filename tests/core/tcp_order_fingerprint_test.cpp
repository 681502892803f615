// The orders the prioritizer gives on replayed real histories are pinned by a fingerprint, so a change
// made for speed or memory (the Q-table's pages, history lookups, parsing) provably changes no order.
// A change meant to change the ranking updates the constants here, with its evidence in docs/agent.md.
// The constants were computed on the dense-table agent, before the paged table and the shared rl::q_update;
// Commons_compress and Commons_io again when the history prior broke equal durations by failure recency
// (their equal durations reorder; APFDc unchanged, NRPA in the fifth decimal; docs/agent.md).
#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "core/replay/dataset.h"
#include "core/tcp/prioritizer.h"
#include "core/util/fnv1a.h"
#include "tests/support/paths.h"

namespace qprio::tcp {
namespace {

// FNV-1a over every cycle's order (test names, newline-separated, a blank line between cycles), ranking
// before learning each cycle as replay and the daemon do, default config (seed 1).
std::uint64_t order_fingerprint(const std::string& history) {
  const replay::Dataset d =
      replay::read_dataset(testing::shared_file(std::filesystem::path("data/tp_rl") / history), replay::Format::automatic);
  Prioritizer prioritizer;
  util::Fnv1a64 hash;
  std::vector<std::string> names;
  for (const replay::Cycle& cycle : d.cycles) {
    const std::vector<MergedResult> merged = merge_retries(cycle.results);
    names.clear();
    for (const MergedResult& m : merged)
      if (!m.skipped()) names.push_back(m.test);
    for (std::size_t i : prioritizer.rank(names)) {
      hash.add(names[i].data(), names[i].size());
      hash.add("\n", 1);
    }
    hash.add("\n", 1);
    prioritizer.learn(merged);
  }
  return hash.value();
}

TEST(OrderFingerprint, IofrolOrdersAreUnchanged) { EXPECT_EQ(order_fingerprint("iofrol.csv"), 17861268067716528123ULL); }
TEST(OrderFingerprint, CommonsCompressOrdersAreUnchanged) {
  EXPECT_EQ(order_fingerprint("Commons_compress.csv"), 16278984685131692003ULL);
}
TEST(OrderFingerprint, CommonsIoOrdersAreUnchanged) { EXPECT_EQ(order_fingerprint("Commons_io.csv"), 16628192303428462123ULL); }

}  // namespace
}  // namespace qprio::tcp
