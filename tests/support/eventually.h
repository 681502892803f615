// eventually: waits for a condition another thread makes true (a pruning thread's delete, a log line).
// The bound only turns a broken thread into a failing test instead of a hanging one; it is not a timing
// assertion. Safe from any thread; the condition is polled on the caller's.
#pragma once

#include <chrono>
#include <thread>

namespace qprio::testing {

template <typename Condition>
bool eventually(Condition&& condition, std::chrono::milliseconds bound = std::chrono::seconds(30)) {
  const auto give_up = std::chrono::steady_clock::now() + bound;
  while (std::chrono::steady_clock::now() < give_up) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return condition();
}

}  // namespace qprio::testing
