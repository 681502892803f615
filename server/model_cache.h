// ModelCache: the committed ProjectModel of every project that has been used, loaded through a
// ModelRepository on first use, plus the per-project write lock that serialises cycles.
// Thread-safe. Readers get an immutable snapshot without waiting for a write in progress; a writer
// holds the project's lock, learns on a copy and publishes the copy only after it has committed, so
// the cached model always equals a committed one.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>

#include "server/model_repository.h"
#include "server/project_model.h"

namespace qprio::server {

class ModelCache {
  struct Entry;

 public:
  // `repository` must outlive the cache.
  explicit ModelCache(ModelRepository& repository);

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

  // Projects whose model is in memory.
  std::size_t size() const;

 private:
  struct Entry {
    std::mutex write_mutex;
    std::mutex snapshot_mutex;
    ProjectModelPtr snapshot;  // guarded by snapshot_mutex
    ProjectModelPtr read() {
      std::lock_guard lock(snapshot_mutex);
      return snapshot;
    }
    void write(ProjectModelPtr s) {
      std::lock_guard lock(snapshot_mutex);
      snapshot = std::move(s);
    }
  };

  struct NameHash {
    using is_transparent = void;
    std::size_t operator()(std::string_view s) const noexcept { return std::hash<std::string_view>{}(s); }
  };

  std::shared_ptr<Entry> find(std::string_view project) const;
  std::shared_ptr<Entry> find_or_create(std::string_view project);

  ModelRepository& repository_;
  mutable std::mutex map_mutex_;
  std::unordered_map<std::string, std::shared_ptr<Entry>, NameHash, std::equal_to<>> entries_;
  // Bumped by every forget(): a reader's load that started before a delete must not resurrect it.
  std::uint64_t generation_ = 0;
};

}  // namespace qprio::server
