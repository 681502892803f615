#include "server/model_cache.h"

namespace qprio::server {

ModelCache::ModelCache(ModelRepository& repository) : repository_(repository) {}

std::shared_ptr<ModelCache::Entry> ModelCache::find(std::string_view project) const {
  std::lock_guard lock(map_mutex_);
  const auto it = entries_.find(project);
  return it == entries_.end() ? nullptr : it->second;
}

std::shared_ptr<ModelCache::Entry> ModelCache::find_or_create(std::string_view project) {
  std::lock_guard lock(map_mutex_);
  auto it = entries_.find(project);
  if (it == entries_.end()) it = entries_.emplace(std::string(project), std::make_shared<Entry>()).first;
  return it->second;
}

ProjectModelPtr ModelCache::get(std::string_view project) {
  if (auto entry = find(project)) {
    if (auto snapshot = entry->read()) return snapshot;
  }
  std::uint64_t generation;
  {
    std::lock_guard lock(map_mutex_);
    generation = generation_;
  }
  // Loaded outside every lock: a slow load never blocks other projects or writers.
  ProjectModelPtr loaded = repository_.load(project);
  if (!loaded) return nullptr;  // unknown projects are not cached: random names cannot fill memory
  std::lock_guard lock(map_mutex_);
  if (generation != generation_) return loaded;  // a delete raced with the load: serve, do not cache
  auto it = entries_.find(project);
  if (it == entries_.end()) it = entries_.emplace(std::string(project), std::make_shared<Entry>()).first;
  Entry& entry = *it->second;
  std::lock_guard snapshot_lock(entry.snapshot_mutex);
  // Keep whichever is newer: a writer may have published a later version meanwhile.
  if (!entry.snapshot || entry.snapshot->version < loaded->version) entry.snapshot = loaded;
  return entry.snapshot;
}

ModelCache::WriteLock ModelCache::lock_for_write(std::string_view project) {
  return WriteLock(*this, find_or_create(project), std::string(project));
}

ModelCache::WriteLock::WriteLock(ModelCache& cache, std::shared_ptr<Entry> entry, std::string project)
    : cache_(cache), entry_(std::move(entry)), project_(std::move(project)), lock_(entry_->write_mutex) {}

ProjectModelPtr ModelCache::WriteLock::current() {
  if (auto snapshot = entry_->read()) return snapshot;
  // Under the write lock nobody else can commit this project, so what the store has is current.
  ProjectModelPtr loaded = cache_.repository_.load(project_);
  if (!loaded) loaded = std::make_shared<const ProjectModel>();
  entry_->write(loaded);
  return loaded;
}

void ModelCache::WriteLock::publish(ProjectModelPtr snapshot) { entry_->write(std::move(snapshot)); }

void ModelCache::WriteLock::invalidate() { entry_->write(nullptr); }

void ModelCache::WriteLock::forget() {
  // The entry stays in the map: its write mutex must remain the one every writer of this project
  // locks, or a writer queued on a removed entry and one on its replacement could commit concurrently.
  std::lock_guard lock(cache_.map_mutex_);
  ++cache_.generation_;
  entry_->write(nullptr);
}

std::size_t ModelCache::size() const {
  std::lock_guard lock(map_mutex_);
  std::size_t loaded = 0;
  for (const auto& [name, entry] : entries_) {
    if (entry->read()) ++loaded;
  }
  return loaded;
}

}  // namespace qprio::server
