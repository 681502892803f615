// LargeRequestLane: the few dedicated threads that serve requests with large bodies (a 100,000-test
// cycle is ~9 MB of JSON, its prioritize ~3 MB). glibc keeps what a thread frees in that thread's arena;
// served by whichever of the HTTP workers took the connection, every large request met a cold arena and
// faulted its ~100 MiB of transient memory in afresh. On the lane it reuses what the previous large
// request freed in the same arena (server/runtime/heap_policy.h bounds how much is kept). Small requests stay on
// the workers, whose arenas keep them from contending for one allocator lock.
// Thread-safe: run() may be called from any number of threads at once; calls start in arrival order,
// each on the first idle lane thread. The destructor lets the queued calls finish, then joins.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <future>
#include <mutex>
#include <thread>
#include <vector>

namespace qprio::server {

// A request body at least this large is served on the lane (a 10,000-test cycle is ~0.9 MB).
inline constexpr std::size_t kLargeBodyBytes = 256u << 10;

class LargeRequestLane {
 public:
  // threads >= 1.
  explicit LargeRequestLane(int threads);
  ~LargeRequestLane();
  LargeRequestLane(const LargeRequestLane&) = delete;
  LargeRequestLane& operator=(const LargeRequestLane&) = delete;

  // Runs `task` on a lane thread and returns when it has finished; what it throws is rethrown here.
  // Returns the seconds the task waited for a lane thread.
  double run(const std::function<void()>& task);
  // Tasks waiting for a lane thread (not counting those running).
  std::size_t queued() const;

 private:
  void serve();

  mutable std::mutex mutex_;
  std::condition_variable wake_;  // a task was queued, or the lane is stopping
  std::deque<std::packaged_task<void()>> queue_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace qprio::server
