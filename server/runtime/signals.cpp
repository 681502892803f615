#include "server/runtime/signals.h"

#include <pthread.h>
#include <signal.h>

#include <ctime>

namespace qprio::server {

namespace {
sigset_t stop_set() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  return set;
}
}  // namespace

StopSignals::StopSignals(std::function<bool(int)> on_signal) : on_signal_(std::move(on_signal)) {
  const sigset_t set = stop_set();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  // A client vanishing mid-response must not kill the daemon.
  ::signal(SIGPIPE, SIG_IGN);
  watcher_ = std::thread([this] { watch(); });
}

StopSignals::~StopSignals() {
  done_ = true;
  if (watcher_.joinable()) watcher_.join();
}

void StopSignals::watch() {
  const sigset_t set = stop_set();
  int received = 0;  // the first stop signal
  bool stopped = false;
  while (!done_) {
    timespec timeout{0, 100'000'000};
    const int sig = sigtimedwait(&set, nullptr, &timeout);
    if (sig > 0 && received == 0) received = sig;
    if (received != 0 && !stopped) stopped = on_signal_(received);
  }
}

}  // namespace qprio::server
