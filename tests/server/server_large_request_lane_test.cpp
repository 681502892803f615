// LargeRequestLane: a task runs on a lane thread while its caller waits, and the wait it reports is the
// time from the call to the task's start (behind a busy lane, at least until the lane is free; never the
// task's own time); one thread serves every task (so one arena holds a large request's memory), what the
// task throws reaches the caller, two threads run two tasks at once, tasks queued when the lane is
// destroyed still run, and a lane without threads is refused.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <future>
#include <memory>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include "server/http/large_request_lane.h"

namespace qprio::server {
namespace {

using Clock = std::chrono::steady_clock;

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

TEST(LargeRequestLane, RunsTheTaskOnALaneThreadAndReturnsAfterIt) {
  LargeRequestLane lane(1);
  std::thread::id ran_on;
  int value = 0;
  const auto called = Clock::now();
  Clock::time_point began;
  const double waited = lane.run([&] {
    began = Clock::now();
    ran_on = std::this_thread::get_id();
    value = 42;
    // The task's own time, which the wait must not count.
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  });
  EXPECT_EQ(value, 42);
  EXPECT_NE(ran_on, std::this_thread::get_id());
  // The wait ends when the task begins: at most the time from the call to the task's first statement.
  EXPECT_LE(waited, seconds(began - called));
}

TEST(LargeRequestLane, ATaskQueuedBehindABusyLaneWaitsUntilTheLaneIsFree) {
  LargeRequestLane lane(1);
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  std::promise<void> first_started;
  std::thread blocker([&] {
    lane.run([&] {
      first_started.set_value();
      released.wait();
    });
  });
  first_started.get_future().wait();
  double waited = -1.0;
  std::thread caller([&] { waited = lane.run([] {}); });
  while (lane.queued() < 1) std::this_thread::yield();
  const auto queued_by = Clock::now();  // the second task was queued before this
  std::this_thread::sleep_for(std::chrono::milliseconds(2));  // so the lane stays busy for a while after it
  const auto freed = Clock::now();  // and it cannot start before this
  release.set_value();
  caller.join();
  blocker.join();
  EXPECT_GE(waited, seconds(freed - queued_by));
}

TEST(LargeRequestLane, OneThreadServesEveryCaller) {
  LargeRequestLane lane(1);
  std::mutex mutex;
  std::set<std::thread::id> lane_threads;
  std::vector<std::thread> callers;
  for (int c = 0; c < 4; ++c) {
    callers.emplace_back([&] {
      for (int k = 0; k < 25; ++k) {
        lane.run([&] {
          std::lock_guard lock(mutex);
          lane_threads.insert(std::this_thread::get_id());
        });
      }
    });
  }
  for (auto& t : callers) t.join();
  EXPECT_EQ(lane_threads.size(), 1u);
}

TEST(LargeRequestLane, WhatTheTaskThrowsReachesTheCaller) {
  LargeRequestLane lane(1);
  EXPECT_THROW(lane.run([] { throw std::runtime_error("bad body"); }), std::runtime_error);
  int after = 0;
  lane.run([&] { after = 1; });  // the lane keeps serving
  EXPECT_EQ(after, 1);
}

TEST(LargeRequestLane, TwoThreadsRunTwoTasksAtOnce) {
  LargeRequestLane lane(2);
  std::mutex mutex;
  std::condition_variable changed;
  int inside = 0;
  bool both_inside = false;
  const auto task = [&] {
    std::unique_lock lock(mutex);
    ++inside;
    changed.notify_all();
    // Each task waits for the other: with one thread this would wait forever, so the bound only keeps a
    // broken lane from hanging the test run.
    both_inside = changed.wait_for(lock, std::chrono::seconds(30), [&] { return inside == 2; }) || both_inside;
  };
  std::thread other([&] { lane.run(task); });
  lane.run(task);
  other.join();
  EXPECT_TRUE(both_inside);
}

TEST(LargeRequestLane, TasksQueuedWhenTheLaneIsDestroyedStillRun) {
  auto lane = std::make_unique<LargeRequestLane>(1);
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  std::promise<void> first_started;
  std::atomic<int> ran{0};
  std::thread blocker([&] {
    lane->run([&] {
      first_started.set_value();
      released.wait();
      ++ran;
    });
  });
  first_started.get_future().wait();
  std::vector<std::thread> waiting;
  for (int c = 0; c < 3; ++c) waiting.emplace_back([&] { lane->run([&] { ++ran; }); });
  while (lane->queued() < 3) std::this_thread::yield();
  std::thread destroyer([&] { lane.reset(); });
  release.set_value();
  destroyer.join();
  blocker.join();
  for (auto& t : waiting) t.join();
  EXPECT_EQ(ran.load(), 4);
}

TEST(LargeRequestLane, ALaneWithoutThreadsIsRefused) {
  EXPECT_THROW(LargeRequestLane(0), std::invalid_argument);
}

}  // namespace
}  // namespace qprio::server
