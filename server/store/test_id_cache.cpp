#include "server/store/test_id_cache.h"

#include <stdexcept>

namespace qprio::store {

std::size_t TestIdCache::find(const CachedProject& project, std::span<const std::string_view> names,
                              std::span<std::int64_t> ids) {
  std::lock_guard lock(mutex_);
  const auto it = entries_.find(project.id);
  if (it == entries_.end() || it->second.project != project || it->second.ids.empty()) {
    for (auto& id : ids) id = 0;
    return 0;
  }
  Entry& e = it->second;
  e.used = ++tick_;
  std::size_t found = 0;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::uint32_t k = e.names.find(names[i]);
    ids[i] = k == util::InternedNames::kAbsent ? 0 : e.ids[k];
    if (ids[i] != 0) ++found;
  }
  return found;
}

void TestIdCache::remember(const CachedProject& project, std::span<const std::string_view> names,
                           std::span<const std::int64_t> ids) {
  if (names.empty()) return;
  std::lock_guard lock(mutex_);
  auto it = entries_.find(project.id);
  if (it != entries_.end() && it->second.project != project) {
    // The row id now names another project (deleted and created again): the old entry is stale.
    bytes_ -= it->second.bytes();
    entries_.erase(it);
    it = entries_.end();
  }
  if (it == entries_.end()) {
    it = entries_.emplace(project.id, Entry{}).first;
    it->second.project = project;
    bytes_ += it->second.bytes();
  }
  Entry& e = it->second;
  bytes_ -= e.bytes();
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (ids[i] <= 0) continue;
    std::uint32_t k = 0;
    try {
      k = e.names.intern(names[i]);
    } catch (const std::length_error&) {
      break;  // 4 GiB of names: the rest stay uncached and are looked up, as any uncached name is
    }
    if (k == e.ids.size()) e.ids.push_back(ids[i]);  // a name cached before keeps its id: committed ids never change
  }
  e.used = ++tick_;
  bytes_ += e.bytes();
  if (e.bytes() > max_bytes_) {
    // Alone above the bound: not cached, rather than evicting every other project for it.
    bytes_ -= e.bytes();
    entries_.erase(it);
    return;
  }
  evict_beyond_bound();
}

void TestIdCache::evict_beyond_bound() {
  // Linear in the number of cached projects, and only while over the bound.
  while (bytes_ > max_bytes_ && !entries_.empty()) {
    auto oldest = entries_.begin();
    for (auto it = entries_.begin(); it != entries_.end(); ++it) {
      if (it->second.used < oldest->second.used) oldest = it;
    }
    bytes_ -= oldest->second.bytes();
    entries_.erase(oldest);
  }
}

void TestIdCache::forget(std::int64_t project_id) {
  std::lock_guard lock(mutex_);
  const auto it = entries_.find(project_id);
  if (it == entries_.end()) return;
  bytes_ -= it->second.bytes();
  entries_.erase(it);
}

void TestIdCache::clear() {
  std::lock_guard lock(mutex_);
  entries_.clear();
  bytes_ = 0;
}

std::size_t TestIdCache::bytes() const {
  std::lock_guard lock(mutex_);
  return bytes_;
}

}  // namespace qprio::store
