#include "server/http/large_request_lane.h"

#include <chrono>
#include <stdexcept>

namespace qprio::server {

LargeRequestLane::LargeRequestLane(int threads) {
  if (threads < 1) throw std::invalid_argument("a large-request lane needs at least one thread");
  threads_.reserve(static_cast<std::size_t>(threads));
  for (int i = 0; i < threads; ++i) threads_.emplace_back([this] { serve(); });
}

LargeRequestLane::~LargeRequestLane() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  for (auto& thread : threads_) thread.join();
}

double LargeRequestLane::run(const std::function<void()>& task) {
  using Clock = std::chrono::steady_clock;
  const auto queued = Clock::now();
  Clock::time_point started;
  std::packaged_task<void()> job([&task, &started] {
    started = Clock::now();
    task();
  });
  std::future<void> done = job.get_future();
  {
    std::lock_guard lock(mutex_);
    if (stopping_) throw std::logic_error("the large-request lane is stopping");
    queue_.push_back(std::move(job));
    // Under the lock: once the task is queued the lane may run it and be destroyed (the destructor takes
    // this lock first), so nothing of the lane is touched after the lock is released.
    wake_.notify_one();
  }
  done.get();  // the future's completion orders `started` before this read
  return std::chrono::duration<double>(started - queued).count();
}

std::size_t LargeRequestLane::queued() const {
  std::lock_guard lock(mutex_);
  return queue_.size();
}

void LargeRequestLane::serve() {
  for (;;) {
    std::packaged_task<void()> job;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      // Queued tasks run even while stopping: each has a caller waiting for it.
      if (queue_.empty()) return;
      job = std::move(queue_.front());
      queue_.pop_front();
    }
    job();  // an exception is stored in the task's future, for run() to rethrow
  }
}

}  // namespace qprio::server
