#include "server/cache/model_cache.h"

namespace qprio::server {

namespace {
std::size_t bytes_of(const ProjectModelPtr& model) { return model ? sizeof(ProjectModel) + model->prioritizer.memory_bytes() : 0; }
}  // namespace

ModelCache::ModelCache(ModelRepository& repository, std::size_t max_bytes) : repository_(repository), max_bytes_(max_bytes) {}

std::shared_ptr<ModelCache::Entry> ModelCache::find_or_create_locked(std::string_view project) {
  auto it = entries_.find(project);
  if (it == entries_.end()) it = entries_.emplace(std::string(project), std::make_shared<Entry>()).first;
  return it->second;
}

ProjectModelPtr ModelCache::read_locked(Entry& entry) {
  if (!entry.snapshot) {
    ++misses_;
    return nullptr;
  }
  ++hits_;
  lru_.splice(lru_.begin(), lru_, entry.lru);
  return entry.snapshot;
}

void ModelCache::store_locked(Entry& entry, ProjectModelPtr model, std::size_t bytes) {
  drop_locked(entry);
  if (!model) return;
  entry.snapshot = std::move(model);
  entry.bytes = bytes;
  bytes_ += bytes;
  lru_.push_front(&entry);
  entry.lru = lru_.begin();
  entry.in_lru = true;
  evict_locked(entry);
}

void ModelCache::drop_locked(Entry& entry) {
  if (!entry.in_lru) return;
  lru_.erase(entry.lru);
  entry.in_lru = false;
  bytes_ -= entry.bytes;
  entry.bytes = 0;
  entry.snapshot.reset();
}

void ModelCache::evict_locked(const Entry& keep) {
  if (max_bytes_ == 0) return;
  while (bytes_ > max_bytes_ && !lru_.empty()) {
    Entry* victim = lru_.back();
    if (victim == &keep) {
      if (lru_.size() == 1) return;  // alone and still too big: keep it, the bound cannot be met otherwise
      lru_.splice(lru_.begin(), lru_, victim->lru);
      continue;
    }
    drop_locked(*victim);
    ++evictions_;
  }
}

ProjectModelPtr ModelCache::get(std::string_view project) {
  std::uint64_t generation;
  {
    std::lock_guard lock(mutex_);
    const auto it = entries_.find(project);
    if (it != entries_.end()) {
      if (auto snapshot = read_locked(*it->second)) return snapshot;
    } else {
      ++misses_;
    }
    generation = generation_;
  }
  // Loaded outside the lock: a slow load never blocks other projects or writers.
  ProjectModelPtr loaded = repository_.load(project);
  if (!loaded) return nullptr;  // unknown projects are not cached: random names cannot fill memory
  const std::size_t bytes = bytes_of(loaded);
  std::lock_guard lock(mutex_);
  if (generation != generation_) return loaded;  // a delete raced with the load: serve, do not cache
  auto entry = find_or_create_locked(project);
  // Keep whichever is newer: a writer may have published a later version meanwhile.
  if (entry->snapshot && entry->snapshot->version >= loaded->version) return read_locked(*entry);
  store_locked(*entry, loaded, bytes);
  return loaded;
}

ModelCache::WriteLock ModelCache::lock_for_write(std::string_view project) {
  std::shared_ptr<Entry> entry;
  {
    std::lock_guard lock(mutex_);
    entry = find_or_create_locked(project);
  }
  return WriteLock(*this, std::move(entry), std::string(project));
}

void ModelCache::discard_unless(std::string_view project, std::optional<std::uint64_t> committed) {
  std::lock_guard lock(mutex_);
  const auto it = entries_.find(project);
  if (it == entries_.end() || !it->second->snapshot) return;
  if (committed && it->second->snapshot->version == *committed) return;
  drop_locked(*it->second);
}

ModelCache::WriteLock::WriteLock(ModelCache& cache, std::shared_ptr<Entry> entry, std::string project)
    : cache_(cache), entry_(std::move(entry)), project_(std::move(project)), lock_(entry_->write_mutex) {}

ProjectModelPtr ModelCache::WriteLock::current() {
  {
    std::lock_guard lock(cache_.mutex_);
    if (auto snapshot = cache_.read_locked(*entry_)) return snapshot;
  }
  // Under the write lock nobody else can commit this project, so what the store has is current.
  ProjectModelPtr loaded = cache_.repository_.load(project_);
  if (!loaded) loaded = std::make_shared<const ProjectModel>();  // a new project: an untrained model
  const std::size_t bytes = bytes_of(loaded);
  std::lock_guard lock(cache_.mutex_);
  cache_.store_locked(*entry_, loaded, bytes);
  return loaded;
}

void ModelCache::WriteLock::publish(ProjectModelPtr snapshot) {
  const std::size_t bytes = bytes_of(snapshot);
  std::lock_guard lock(cache_.mutex_);
  cache_.store_locked(*entry_, std::move(snapshot), bytes);
}

void ModelCache::WriteLock::invalidate() {
  std::lock_guard lock(cache_.mutex_);
  cache_.drop_locked(*entry_);
}

void ModelCache::WriteLock::forget() {
  std::lock_guard lock(cache_.mutex_);
  ++cache_.generation_;
  cache_.drop_locked(*entry_);
}

std::size_t ModelCache::size() const {
  std::lock_guard lock(mutex_);
  return lru_.size();
}

ModelCacheStats ModelCache::stats() const {
  std::lock_guard lock(mutex_);
  return {bytes_, max_bytes_, lru_.size(), hits_, misses_, evictions_};
}

}  // namespace qprio::server
