// WordChecksum64: a fast 64-bit checksum of a byte string, eight bytes per step (MurmurHash3's 64-bit
// block mix and final avalanche), for blobs too large for byte-wise FNV-1a: FNV's one multiply per
// byte is a dependency chain of ~4 cycles a byte, which on a 200 kB blob written at every commit costs
// half a millisecond; this runs at about a byte a cycle. Detects accidental corruption; not for
// anything an adversary must not be able to collide. Pure function; thread-safe.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>

namespace qprio::util {

inline std::uint64_t word_checksum64(std::span<const std::uint8_t> bytes) noexcept {
  static_assert(std::endian::native == std::endian::little, "checksums read words little-endian");
  constexpr std::uint64_t k1 = 0x87c37b91114253d5ULL, k2 = 0x4cf5ad432745937fULL;
  const auto mix = [](std::uint64_t w) noexcept { return std::rotl(w * k1, 31) * k2; };
  std::uint64_t h = 0x9e3779b97f4a7c15ULL ^ (static_cast<std::uint64_t>(bytes.size()) * k2);
  std::size_t i = 0;
  for (; i + 8 <= bytes.size(); i += 8) {
    std::uint64_t w;
    std::memcpy(&w, bytes.data() + i, 8);
    h ^= mix(w);
    h = std::rotl(h, 27) * 5 + 0x52dce729;
  }
  std::uint64_t tail = 0;
  for (unsigned shift = 0; i < bytes.size(); ++i, shift += 8) tail |= std::uint64_t{bytes[i]} << shift;
  h ^= mix(tail);
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdULL;
  h ^= h >> 33;
  h *= 0xc4ceb9fe1a85ec53ULL;
  h ^= h >> 33;
  return h;
}

}  // namespace qprio::util
