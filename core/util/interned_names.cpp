#include "core/util/interned_names.h"

#include <functional>
#include <stdexcept>

namespace qprio::util {

std::uint64_t InternedNames::hash_of(std::string_view name) noexcept {
  return static_cast<std::uint64_t>(std::hash<std::string_view>{}(name));
}

std::size_t InternedNames::probe(std::string_view name, std::uint64_t hash) const noexcept {
  const std::size_t mask = slots_.size() - 1;
  const std::uint64_t tag = hash >> 32;
  for (std::size_t k = static_cast<std::size_t>(hash) & mask;; k = (k + 1) & mask) {
    const std::uint64_t slot = slots_[k];
    if (slot == 0) return k;
    if ((slot >> 32) == tag && this->name(static_cast<std::uint32_t>(slot) - 1) == name) return k;
  }
}

std::uint32_t InternedNames::find(std::string_view name) const noexcept {
  if (slots_.empty()) return kAbsent;
  const std::uint64_t slot = slots_[probe(name, hash_of(name))];
  return slot == 0 ? kAbsent : static_cast<std::uint32_t>(slot) - 1;
}

std::uint32_t InternedNames::intern(std::string_view name) {
  if (2 * (ends_.size() + 1) > slots_.size()) grow(ends_.size() + 1);
  const std::uint64_t hash = hash_of(name);
  const std::size_t k = probe(name, hash);
  if (slots_[k] != 0) return static_cast<std::uint32_t>(slots_[k]) - 1;
  if (ends_.size() >= kAbsent - 1 || bytes_.size() + name.size() > 0xffffffffu)
    throw std::length_error("too many interned names");
  const auto id = static_cast<std::uint32_t>(ends_.size());
  bytes_.append(name);
  ends_.push_back(static_cast<std::uint32_t>(bytes_.size()));
  slots_[k] = (hash >> 32) << 32 | (std::uint64_t{id} + 1);
  return id;
}

void InternedNames::reserve(std::size_t names, std::size_t bytes) {
  bytes_.reserve(bytes);
  ends_.reserve(names);
  if (2 * names > slots_.size()) grow(names);
}

void InternedNames::grow(std::size_t names) {
  std::size_t size = 16;
  while (size < 2 * names) size *= 2;
  std::vector<std::uint64_t> old(size, 0);
  old.swap(slots_);
  const std::size_t mask = size - 1;
  for (const std::uint64_t slot : old) {
    if (slot == 0) continue;
    const std::uint32_t id = static_cast<std::uint32_t>(slot) - 1;
    std::size_t k = static_cast<std::size_t>(hash_of(name(id))) & mask;
    while (slots_[k] != 0) k = (k + 1) & mask;
    slots_[k] = slot;
  }
}

std::size_t InternedNames::memory_bytes() const noexcept {
  return bytes_.capacity() + ends_.capacity() * sizeof(std::uint32_t) + slots_.capacity() * sizeof(std::uint64_t);
}

}  // namespace qprio::util
