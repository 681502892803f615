// ModelCache: the in-memory Prioritizer of every project that has been used, each paired with the
// model version it was committed as, plus the per-project write lock that serialises cycles.
// Thread-safe. Readers get an immutable snapshot without waiting for a write in progress; a writer
// holds the project's lock, learns on a copy and publishes the copy only after it has committed, so
// the cached model always equals a committed one.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>

#include "core/tcp/prioritizer.h"

namespace qprio::server {

struct ModelSnapshot {
  tcp::Prioritizer prioritizer;
  std::uint64_t version = 0;  // 0: no cycle committed yet
};

using SnapshotPtr = std::shared_ptr<const ModelSnapshot>;

class ModelCache {
  struct Entry;

 public:
  // Loads a project's committed model from the store; nullptr when the project does not exist.
  using Loader = std::function<SnapshotPtr(std::string_view project)>;

  explicit ModelCache(Loader loader);

  // The current snapshot, loading it on first use; nullptr for a project the store does not know.
  SnapshotPtr get(std::string_view project);

  // Exclusive access for one write to `project`. While held, no other writer of the project runs;
  // readers continue on the published snapshot.
  class WriteLock {
   public:
    // The committed snapshot (loaded if needed); a fresh untrained one for a new project.
    SnapshotPtr current();
    // Publishes a snapshot that has been committed.
    void publish(SnapshotPtr snapshot);
    // Drops the cached snapshot so the next current() reloads the committed one.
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
    SnapshotPtr snapshot;  // guarded by snapshot_mutex
    SnapshotPtr read() {
      std::lock_guard lock(snapshot_mutex);
      return snapshot;
    }
    void write(SnapshotPtr s) {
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

  Loader loader_;
  mutable std::mutex map_mutex_;
  std::unordered_map<std::string, std::shared_ptr<Entry>, NameHash, std::equal_to<>> entries_;
  // Bumped by every forget(): a reader's load that started before a delete must not resurrect it.
  std::uint64_t generation_ = 0;
};

}  // namespace qprio::server
