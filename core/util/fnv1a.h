// Fnv1a64: the 64-bit FNV-1a hash, streaming, the one non-cryptographic hash of qprio (blob checksums,
// request content hashes). Not for anything an adversary must not be able to collide.
// A plain value; not thread-safe to feed from two threads at once.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace qprio::util {

class Fnv1a64 {
 public:
  static constexpr std::uint64_t kOffsetBasis = 0xcbf29ce484222325ULL;
  static constexpr std::uint64_t kPrime = 0x100000001b3ULL;

  // A different basis gives an independent stream over the same bytes (two streams: 128 bits).
  explicit constexpr Fnv1a64(std::uint64_t basis = kOffsetBasis) noexcept : state_(basis) {}

  constexpr void add(std::span<const std::uint8_t> bytes) noexcept {
    for (std::uint8_t b : bytes) {
      state_ ^= b;
      state_ *= kPrime;
    }
  }
  void add(const void* data, std::size_t n) noexcept { add({static_cast<const std::uint8_t*>(data), n}); }

  constexpr std::uint64_t value() const noexcept { return state_; }

 private:
  std::uint64_t state_;
};

inline std::uint64_t fnv1a64(std::span<const std::uint8_t> bytes) noexcept {
  Fnv1a64 h;
  h.add(bytes);
  return h.value();
}

}  // namespace qprio::util
