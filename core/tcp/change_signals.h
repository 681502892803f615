// ChangeSignals: what one cycle's change says about each test it ranks or trains on, from the test's
// id and file, the change, and the project's ChangeEvidence from earlier cycles only:
//   own        the test's own file changed (test_file.h);
//   co_failure the strongest co-failure rate over the changed files and their directories
//              (ChangeEvidence::Rate::value), with the key it came from;
//   names      the share of the test's name weight (its tokens, weighted by rarity among the tests ranked
//              together, idf) that the changed paths mention.
// Each becomes a small level, and the three levels one per-test change level: the order the agent's
// pair state compares (pair_state.h, change_bucket). Pure functions; thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/tcp/change_evidence.h"
#include "core/tcp/change_set.h"
#include "core/tcp/name_facts.h"

namespace qprio::tcp {

struct ChangeSignal {
  bool own = false;
  double co_failure = 0.0;
  ChangeEvidence::Rate co_rate;  // the rate co_failure is the value of
  std::string_view co_key;       // the changed file or directory it was learned under (a key of the ChangeSet)
  double names = 0.0;
};

// One test as the signals read it: its id, its file (empty: unknown) and its dense id in the
// prioritizer (ChangeEvidence's test ids; 0xffffffff for a test never learned, which has no co-failure).
struct ChangeSubject {
  std::string_view test;
  std::string_view file;
  std::uint32_t id = 0xffffffffu;
  // What the prioritizer worked out of its known names once (null, or an id it has none for: worked out here).
  const NameFacts* facts = nullptr;
};

// The signals of every subject, in order. Empty `changes`: every signal is zero.
std::vector<ChangeSignal> change_signals(const ChangeSet& changes, const ChangeEvidence& evidence,
                                         std::span<const ChangeSubject> subjects);

// Levels of co_failure (0 below 0.05, 1 from there, 2 from 0.15, 3 from 0.4) and of names (0 below 0.2,
// 1 from there, 2 from 0.5): coarse, so that a pair state's change bucket says "clearly stronger". The change level packs own, then the
// co-failure level, then the names level, so a higher level is stronger evidence in that lexicographic
// order; 0 means no signal.
std::uint8_t change_level(const ChangeSignal& signal) noexcept;
inline constexpr std::uint8_t kOwnLevel = 0x10;
inline constexpr std::uint8_t kCoFailureLevels = 0x0c;
inline constexpr std::size_t kLevelsPerSignal = 4;
inline std::uint8_t co_failure_level(std::uint8_t level) noexcept { return (level >> 2) & 3u; }
inline std::uint8_t names_level(std::uint8_t level) noexcept { return level & 3u; }

}  // namespace qprio::tcp
