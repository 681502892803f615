// NameIndex: where each distinct name sits in a sequence the caller owns, as an open-addressing table of
// 32-bit positions (no node, no copy of the name), for the loops that meet 100,000 names per request.
// Not thread-safe; the names it points at must stay put and unchanged while it is used.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string_view>
#include <utility>
#include <vector>

namespace qprio::util {

// NameAt: std::string_view(std::uint32_t position), the name held at a position.
template <class NameAt>
class NameIndex {
 public:
  static constexpr std::uint32_t kAbsent = 0xffffffffu;

  NameIndex(std::size_t expected, NameAt name_at) : name_at_(std::move(name_at)) { resize(expected); }

  // The position recorded for `name`, or `position` (now recorded for it) when it has none.
  std::uint32_t find_or_add(std::string_view name, std::uint32_t position) {
    if (2 * (count_ + 1) > slots_.size()) resize(2 * count_ + 2);
    std::size_t k = slot_of(name);
    if (slots_[k] != kAbsent) return slots_[k];
    slots_[k] = position;
    ++count_;
    return position;
  }

 private:
  std::size_t slot_of(std::string_view name) const {
    const std::size_t mask = slots_.size() - 1;
    std::size_t k = std::hash<std::string_view>{}(name) & mask;
    while (slots_[k] != kAbsent && name_at_(slots_[k]) != name) k = (k + 1) & mask;
    return k;
  }
  // At most half full, a power of two.
  void resize(std::size_t entries) {
    std::size_t size = 16;
    while (size < 2 * entries) size *= 2;
    std::vector<std::uint32_t> old(size, kAbsent);
    old.swap(slots_);
    for (const std::uint32_t p : old)
      if (p != kAbsent) slots_[slot_of(name_at_(p))] = p;
  }

  NameAt name_at_;
  std::vector<std::uint32_t> slots_;
  std::size_t count_ = 0;
};

}  // namespace qprio::util
