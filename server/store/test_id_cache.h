// TestIdCache: per project, the ids of its tests by name, as committed, so a commit of a cycle whose tests
// are known needs no lookup of each name in the `tests` table (100,000 indexed SELECTs were an eighth of
// a 100,000-test POST on SQLite; on PostgreSQL the lookup was an upsert of every test row).
//
// Why it can be trusted: a test row of a project is never deleted or renamed while its project row
// exists (retention deletes results, repair rewrites histories; only the project's deletion cascades
// to its tests). A project is identified by its row id *and* its created_at, so a project deleted and
// created again (SQLite may reuse a rowid, another replica may re-create it) is another entry. The stores
// add only ids of transactions that committed, forget a project they delete, and clear everything when
// they cannot tell what happened to the database (SQLite: another connection wrote it; imports).
//
// Memory is bounded: per project, the names in a util::InternedNames (one buffer of names and an
// open-addressing table of ids) beside the test ids by interned id (about 60-75 bytes per test of 30-byte
// names, with the tables' growth slack); beyond `max_bytes` the least recently used projects
// are dropped, and a project larger than the bound is not cached at all (its commits look names up).
//
// Thread-safety: every method may be called from any thread; one mutex guards the whole cache (a lookup
// of a batch holds it for the batch: a few milliseconds for 100,000 names).
#pragma once

#include <cstddef>
#include <cstdint>
#include <mutex>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "core/util/interned_names.h"

namespace qprio::store {

// Which project a cached id belongs to: its row id and its creation time (see above).
struct CachedProject {
  std::int64_t id = 0;
  std::int64_t created_at = 0;
  friend bool operator==(const CachedProject&, const CachedProject&) = default;
};

class TestIdCache {
 public:
  explicit TestIdCache(std::size_t max_bytes) : max_bytes_(max_bytes) {}

  // ids[i] = the cached id of names[i], or 0 when it is not cached. Returns how many were found.
  std::size_t find(const CachedProject& project, std::span<const std::string_view> names, std::span<std::int64_t> ids);

  // Adds names[i] -> ids[i] (ids > 0, of a committed transaction); names already cached are kept.
  void remember(const CachedProject& project, std::span<const std::string_view> names,
                std::span<const std::int64_t> ids);

  void forget(std::int64_t project_id);  // every entry with that row id, whatever its created_at
  void clear();

  std::size_t bytes() const;  // approximate heap bytes held, for tests and figures

 private:
  struct Entry {
    CachedProject project;
    util::InternedNames names;        // the cached names, each with a dense index
    std::vector<std::int64_t> ids;    // ids[k]: the test id of the name interned as k (> 0)
    std::uint64_t used = 0;   // tick of the last find/remember, for least-recently-used eviction
    std::size_t bytes() const noexcept {
      return names.memory_bytes() + ids.capacity() * sizeof(std::int64_t) + sizeof(Entry);
    }
  };

  void evict_beyond_bound();

  const std::size_t max_bytes_;
  mutable std::mutex mutex_;
  std::unordered_map<std::int64_t, Entry> entries_;  // by project row id
  std::size_t bytes_ = 0;
  std::uint64_t tick_ = 0;
};

}  // namespace qprio::store
