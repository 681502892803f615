// NameHeads: the byte order of test names as 8-byte integer heads, the one name tie-break of every sort
// that meets 100,000 names. The prefix all names of a list share (a package path, as a rule) tells none
// of them apart, so each head holds the 8 bytes after it, big-endian and zero-padded: wherever two heads
// differ they order as the names do, and only equal heads need the names themselves.
// Pure; thread-safe. The names must outlive the heads' use.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace qprio::tcp {

class NameHeads {
 public:
  // Heads relative to the prefix shared by every name `name_at(0 .. n-1)` returns.
  template <class NameAt>
  static NameHeads of(std::size_t n, NameAt&& name_at) noexcept {
    if (n == 0) return NameHeads(0);
    const std::string_view first = name_at(std::size_t{0});
    std::size_t shared = first.size();
    for (std::size_t i = 1; i < n && shared > 0; ++i) {
      const std::string_view b = name_at(i);
      std::size_t k = 0;
      while (k < shared && k < b.size() && first[k] == b[k]) ++k;
      shared = k;
    }
    return NameHeads(shared);
  }

  std::uint64_t head(std::string_view name) const noexcept {
    std::uint64_t h = 0;
    for (std::size_t k = 0; k < 8; ++k) {
      const std::size_t at = shared_ + k;
      h = h << 8 | (at < name.size() ? static_cast<unsigned char>(name[at]) : 0u);
    }
    return h;
  }

  // a < b (byte order) for two names of the list, given their heads.
  static bool before(std::uint64_t head_a, std::string_view a, std::uint64_t head_b, std::string_view b) noexcept {
    if (head_a != head_b) return head_a < head_b;
    return a < b;
  }

 private:
  explicit NameHeads(std::size_t shared) noexcept : shared_(shared) {}
  std::size_t shared_;
};

}  // namespace qprio::tcp
