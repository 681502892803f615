// StopSignals: turns SIGTERM/SIGINT into one call of a stop callback on a dedicated thread, so the
// HTTP server can stop accepting and drain in flight. Construct in main before any other thread
// starts (the signals are blocked in every thread created afterwards); not copyable.
#pragma once

#include <atomic>
#include <functional>
#include <thread>

namespace qprio::server {

class StopSignals {
 public:
  // `on_signal` returns true once the stop took effect; it is retried until then (a signal can arrive
  // before the server has started serving).
  explicit StopSignals(std::function<bool(int signal)> on_signal);
  ~StopSignals();  // ends the watcher thread
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  void watch();

  std::function<bool(int)> on_signal_;
  std::atomic<bool> done_{false};
  std::thread watcher_;
};

}  // namespace qprio::server
