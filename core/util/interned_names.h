// InternedNames: an append-only table that gives each distinct name a dense 32-bit id (0, 1, 2, ... in the
// order first interned) and the name of an id back. The names live in one buffer and the index is an
// open-addressing table of ids with a 32-bit fragment of each name's hash, so a table of 100,000 names is
// a handful of flat arrays: copied with a few memcpys, looked up with about one name compare per probe.
// Not thread-safe for writers; const methods may run concurrently. Ids never change once given.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace qprio::util {

class InternedNames {
 public:
  static constexpr std::uint32_t kAbsent = 0xffffffffu;

  // The id of `name`, or kAbsent.
  std::uint32_t find(std::string_view name) const noexcept;
  // The id of `name`, given the next id when it had none. Throws std::length_error beyond 2^32 - 2 names
  // or 4 GiB of name bytes.
  std::uint32_t intern(std::string_view name);
  std::string_view name(std::uint32_t id) const noexcept {
    const std::uint32_t begin = id == 0 ? 0 : ends_[id - 1];
    return std::string_view(bytes_.data() + begin, ends_[id] - begin);
  }
  std::size_t size() const noexcept { return ends_.size(); }
  void reserve(std::size_t names, std::size_t bytes);
  // Heap bytes held (capacities).
  std::size_t memory_bytes() const noexcept;

 private:
  // Slot: the id + 1 in the low 32 bits (0: empty), the hash's high 32 bits above.
  static std::uint64_t hash_of(std::string_view name) noexcept;
  std::size_t probe(std::string_view name, std::uint64_t hash) const noexcept;  // its slot or the empty one
  void grow(std::size_t names);

  std::string bytes_;
  std::vector<std::uint32_t> ends_;   // end offset in bytes_ of each id's name
  std::vector<std::uint64_t> slots_;  // a power of two, at most half full
};

}  // namespace qprio::util
