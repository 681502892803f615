// ModelCache: the committed ProjectModel of the projects in use, loaded through a ModelRepository on first
// use and bounded in memory (least recently used projects are evicted, and reloaded on their next request),
// plus the per-project write lock that serialises cycles.
// Thread-safe. Readers get an immutable snapshot without waiting for a write in progress; a writer holds
// the project's lock, learns on a copy and publishes the copy only after it has committed, so the cached
// model always equals a committed one. Eviction only drops the cache's reference: a request already
// holding a snapshot keeps using it.
#pragma once

#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>

#include "server/cache/model_cache_stats.h"
#include "server/cache/model_repository.h"
#include "server/service/project_model.h"

namespace qprio::server {

class ModelCache {
  struct Entry;

 public:
  // `repository` must outlive the cache. `max_bytes` 0: no bound. The model being published or loaded is
  // never evicted to make room for itself, so one project larger than the bound still works (alone).
  explicit ModelCache(ModelRepository& repository, std::size_t max_bytes = 0);

  // The committed model, loaded on first use; nullptr for a project the repository does not know.
  ProjectModelPtr get(std::string_view project);

  // Exclusive access for one write to `project`. While held, no other writer of the project runs;
  // readers continue on the published snapshot.
  class WriteLock {
   public:
    // The committed model (loaded if needed); a fresh untrained one for a new project.
    ProjectModelPtr current();
    // Publishes a model that has been committed.
    void publish(ProjectModelPtr model);
    // Drops the cached model so the next current() reloads the committed one.
    void invalidate();
    // Forgets the project's model (after it was deleted from the store).
    void forget();

   private:
    friend class ModelCache;
    WriteLock(ModelCache& cache, std::shared_ptr<Entry> entry, std::string project);
    ModelCache& cache_;
    std::shared_ptr<Entry> entry_;
    std::string project_;
    std::unique_lock<std::mutex> lock_;
  };
  WriteLock lock_for_write(std::string_view project);

  // Drops the cached model of `project` unless it has version `committed` (nullopt: drops it in any
  // case), so the next get() loads what is committed: how a replica follows commits of another one.
  void discard_unless(std::string_view project, std::optional<std::uint64_t> committed);

  // Projects whose model is in memory.
  std::size_t size() const;
  ModelCacheStats stats() const;

 private:
  // One per project that has been used. It stays in the map after eviction or deletion (a few dozen
  // bytes): its write mutex must remain the one every writer of the project locks.
  struct Entry {
    std::mutex write_mutex;
    // Guarded by the cache's mutex_:
    ProjectModelPtr snapshot;
    std::size_t bytes = 0;
    bool in_lru = false;
    std::list<Entry*>::iterator lru;  // valid while in_lru; front = most recently used
  };

  struct NameHash {
    using is_transparent = void;
    std::size_t operator()(std::string_view s) const noexcept { return std::hash<std::string_view>{}(s); }
  };

  std::shared_ptr<Entry> find_or_create_locked(std::string_view project);
  ProjectModelPtr read_locked(Entry& entry);  // the snapshot, marked most recently used; counts hit/miss
  void store_locked(Entry& entry, ProjectModelPtr model, std::size_t bytes);
  void drop_locked(Entry& entry);
  void evict_locked(const Entry& keep);

  ModelRepository& repository_;
  const std::size_t max_bytes_;
  mutable std::mutex mutex_;  // the map, every entry's snapshot fields, the LRU list and the counters
  std::unordered_map<std::string, std::shared_ptr<Entry>, NameHash, std::equal_to<>> entries_;
  std::list<Entry*> lru_;
  std::size_t bytes_ = 0;
  std::uint64_t hits_ = 0, misses_ = 0, evictions_ = 0;
  // Bumped by every forget(): a reader's load that started before a delete must not resurrect it.
  std::uint64_t generation_ = 0;
};

}  // namespace qprio::server
