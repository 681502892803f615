// Shards: an ordered list of tests dealt out to N parallel jobs, and the stable split a client falls
// back to without a server. Pure functions; thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

namespace qprio::tcp {

inline constexpr std::size_t kMaxShards = 256;

struct Shard {
  std::vector<std::size_t> tests;  // indices into the dealt list, in its order
  double expected_seconds = 0.0;
};

// Deals the tests out in the given (priority) order, each to the shard with the least expected time so
// far, the lowest index on ties: every shard starts with its share of the likely failures, and the
// expected times end within one longest test of each other (the test that made a shard the longest
// went to the then-shortest one). `durations[i]` is test i's expected seconds, empty when unknown;
// an unknown one counts as the median of the known ones (the lower middle of an even count), and as
// 1 s when none is known, so a list without any timing splits evenly by count.
// Requires 1 <= shards; returns exactly `shards` entries (some empty when there are fewer tests).
std::vector<Shard> deal_shards(std::span<const std::optional<double>> durations, std::size_t shards);

// The expected seconds deal_shards assumes for a test without a known duration.
double unknown_duration(std::span<const std::optional<double>> durations);

// The 0-based shard of `test` in a split of an input list among `shards` jobs that depends on nothing
// but the id (64-bit FNV-1a, modulo): N jobs with the same N each run a disjoint share, together
// every test exactly once, whatever order each got the list in. Requires 1 <= shards.
std::size_t stable_shard(std::string_view test, std::size_t shards) noexcept;

}  // namespace qprio::tcp
