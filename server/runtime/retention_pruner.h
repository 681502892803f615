// RetentionPruner: bounded storage (--retain-cycles N). Keeps the raw results of each project's
// newest N cycles and removes older ones on its own thread, in small transactions (a few thousand
// rows each, with a pause between them), so no request ever waits for a large delete. Cycle rows,
// evaluations, histories and the model are kept: ranking does not change.
// Thread-safe: notify() may be called from any thread; the pruning thread is started by the
// constructor and joined by stop() or the destructor.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <set>
#include <string>
#include <string_view>
#include <thread>
#include <unordered_map>

#include "server/runtime/metrics.h"

namespace qprio::store {
class Store;
}

namespace qprio::server {

struct RetentionOptions {
  std::uint64_t retain_cycles = 2000;  // > 0
  std::size_t rows_per_step = 5000;    // one transaction deletes about this many rows (at least one cycle)
  std::size_t cycles_per_step = 500;   // and visits at most this many cycles
  std::chrono::milliseconds pause{5};  // between two steps: commits of requests get the writer
  std::chrono::seconds retry_after{5}; // after a store error
};

class RetentionPruner {
 public:
  // Starts the thread, which first goes over every project once. `store` and `metrics` must
  // outlive the pruner.
  RetentionPruner(store::Store& store, Metrics& metrics, RetentionOptions options);
  ~RetentionPruner();
  RetentionPruner(const RetentionPruner&) = delete;
  RetentionPruner& operator=(const RetentionPruner&) = delete;

  // A cycle of `project` was committed: it may have pushed an old one out of the window.
  void notify(std::string_view project);
  // `project` was deleted: what the pruner knew of it is void. Without this, a project created again
  // under the name may get the deleted one's id (SQLite reuses the highest rowid), and the pruner would
  // resume past the new project's first cycles and never prune them.
  void forget(std::string_view project);
  // Finishes the current step and joins the thread. Idempotent.
  void stop();

 private:
  void run();
  // Prunes one project until nothing is left or stop was asked; false after a store error.
  bool prune(const std::string& project, bool at_start);
  // Whether `project` was forgotten since the last call (and clears the mark).
  bool take_forgotten(const std::string& project);

  store::Store& store_;
  Metrics& metrics_;
  RetentionOptions options_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::set<std::string> pending_;  // guarded by mutex_
  bool all_pending_ = true;        // guarded by mutex_: go over every project (at start)
  bool stopping_ = false;          // guarded by mutex_
  std::set<std::string> forgotten_;  // guarded by mutex_: deleted since the pruning thread last looked
  // Pruning thread only: per project, its id and the seq up to which results are known gone.
  struct Progress {
    std::int64_t project_id = 0;
    std::uint64_t through_seq = 0;
  };
  std::unordered_map<std::string, Progress> progress_;
  std::thread thread_;  // last: started after everything it uses exists
};

}  // namespace qprio::server
