// Durability and concurrency of a real qpriod: restart persistence (the same model answers), kill -9
// in the middle of a stream of posts (every acknowledged cycle intact, no partial cycle), concurrent
// readers and writers on several projects, and SIGTERM finishing a request in flight.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <condition_variable>
#include <fstream>
#include <iterator>
#include <sstream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/rl/rng.h"
#include "tests/support/api_calls.h"
#include "tests/support/daemon.h"

using nlohmann::json;
using qprio::testing::Daemon;
using qprio::testing::post;

namespace {

using namespace std::chrono_literals;

std::string numbered(const char* prefix, int i) { return std::string(prefix).append(std::to_string(i)); }

// Cycle `c` of a deterministic suite of `n` tests; test k fails when (k * 7 + c) % 11 == 0.
json cycle_body(const std::string& id, int c, int n) {
  json results = json::array();
  for (int k = 0; k < n; ++k) {
    const bool failed = (k * 7 + c) % 11 == 0 || (k % 13 == 3 && c % 2 == 0);
    results.push_back({{"test", numbered("t", k)}, {"verdict", failed ? "failed" : "passed"}, {"duration", 0.5 + k % 5}});
  }
  return {{"cycle", id}, {"results", std::move(results)}};
}

// CPU time (user + system, in clock ticks) the process has used so far; 0 when /proc cannot tell.
long cpu_ticks(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // The command name (field 2) may hold spaces; the fields after its closing parenthesis do not.
  const auto close = stat.rfind(')');
  if (close == std::string::npos) return 0;
  std::istringstream fields(stat.substr(close + 2));
  std::string field;
  long utime = 0, stime = 0;
  for (int i = 3; i <= 15 && fields >> field; ++i) {
    if (i == 14) utime = std::stol(field);
    if (i == 15) stime = std::stol(field);
  }
  return utime + stime;
}

json get_json(httplib::Client& cli, const std::string& path) {
  auto res = cli.Get(path);
  EXPECT_TRUE(res) << path;
  if (!res) return json();
  EXPECT_EQ(res->status, 200) << path << " " << res->body;
  return json::parse(res->body);
}

}  // namespace

class DaemonDurability : public qprio::testing::DaemonBackendTest {};
INSTANTIATE_DAEMON_BACKENDS(DaemonDurability);

TEST_P(DaemonDurability, RestartKeepsEveryCycleAndTheSameModelAnswers) {
  Daemon daemon(options());
  std::vector<std::string> answers;
  {
    auto cli = daemon.client();
    for (int c = 0; c < 12; ++c) {
      auto res = post(cli, "/api/v1/projects/keep/cycles", cycle_body(numbered("c", c), c, 40));
      ASSERT_TRUE(res);
      ASSERT_EQ(res->status, 201) << res->body;
      answers.push_back(res->body);
    }
  }
  json probe_tests = json::array();
  for (int k = 0; k < 40; ++k) probe_tests.push_back(numbered("t", k));
  probe_tests.push_back("never-seen");
  auto cli = daemon.client();
  const json before = json::parse(post(cli, "/api/v1/projects/keep/prioritize", {{"tests", probe_tests}})->body);
  const json before_get = get_json(cli, "/api/v1/projects/keep/prioritize");
  const json summary_before = get_json(cli, "/api/v1/projects/keep");

  ASSERT_EQ(daemon.stop(), 0) << daemon.log();
  daemon.restart();
  auto after_cli = daemon.client();
  const json after = json::parse(post(after_cli, "/api/v1/projects/keep/prioritize", {{"tests", probe_tests}})->body);
  EXPECT_EQ(after, before);
  EXPECT_EQ(get_json(after_cli, "/api/v1/projects/keep/prioritize"), before_get);
  EXPECT_EQ(get_json(after_cli, "/api/v1/projects/keep"), summary_before);
  // A retry after the restart still gets the original answer.
  auto retry = post(after_cli, "/api/v1/projects/keep/cycles", cycle_body("c3", 3, 40));
  ASSERT_TRUE(retry);
  EXPECT_EQ(retry->status, 200);
  EXPECT_EQ(json::parse(retry->body), json::parse(answers[3]));
  // And training continues from the restored model.
  auto next = post(after_cli, "/api/v1/projects/keep/cycles", cycle_body("c12", 12, 40));
  ASSERT_TRUE(next);
  EXPECT_EQ(next->status, 201);
  EXPECT_EQ(json::parse(next->body)["model_version"], 13);
}

TEST_P(DaemonDurability, KillNineMidStreamLosesNoAcknowledgedCycle) {
  Daemon daemon(options());
  constexpr int kTests = 200;
  std::mutex mutex;
  std::vector<std::pair<int, std::string>> acknowledged;  // cycle number, 201 body
  std::atomic<bool> stop{false};
  std::atomic<int> acks{0};
  std::atomic<bool> writer_done{false};
  std::thread writer([&] {
    auto cli = daemon.client();
    cli.set_keep_alive(true);
    for (int c = 0; c < 1000 && !stop; ++c) {
      auto res = post(cli, "/api/v1/projects/crash/cycles", cycle_body(numbered("c", c), c, kTests));
      if (!res) break;  // the daemon died under us
      if (res->status == 201) {
        std::lock_guard lock(mutex);
        acknowledged.emplace_back(c, res->body);
        ++acks;
      }
    }
    writer_done = true;
  });
  // Bounded by the writer: should it stop early, the assertion below reports it instead of a hang.
  while (acks < 8 && !writer_done) std::this_thread::sleep_for(2ms);
  daemon.kill9();
  stop = true;
  writer.join();
  ASSERT_GE(acknowledged.size(), 8u);

  daemon.restart();
  auto cli = daemon.client();
  const json summary = get_json(cli, "/api/v1/projects/crash");
  const auto acked = static_cast<int>(acknowledged.size());
  // The request in flight at the kill may or may not have committed, but nothing beyond it.
  EXPECT_GE(summary["cycles"].get<int>(), acked);
  EXPECT_LE(summary["cycles"].get<int>(), acked + 1);
  EXPECT_EQ(summary["model_version"], summary["cycles"]);
  // Every cycle is whole: all its tests, its failures and an evaluation.
  const json evaluation = get_json(cli, "/api/v1/projects/crash/evaluation?limit=10000");
  ASSERT_EQ(evaluation["cycles"].size(), summary["cycles"].get<std::size_t>());
  int failures = 0;
  for (std::size_t i = 0; i < evaluation["cycles"].size(); ++i) {
    const json& row = evaluation["cycles"][i];
    EXPECT_EQ(row["cycle"], numbered("c", static_cast<int>(i)));
    EXPECT_EQ(row["tests"], kTests);
    failures += row["failures"].get<int>();
  }
  EXPECT_EQ(summary["failures"], failures);
  // Each acknowledged cycle answers its retry with the original body.
  for (const auto& [c, body] : acknowledged) {
    auto retry = post(cli, "/api/v1/projects/crash/cycles", cycle_body(numbered("c", c), c, kTests));
    ASSERT_TRUE(retry);
    EXPECT_EQ(retry->status, 200) << "cycle " << c;
    EXPECT_EQ(json::parse(retry->body), json::parse(body)) << "cycle " << c;
  }
  // The model answering now is the one the last committed cycle produced, and it keeps learning.
  const int committed = summary["cycles"].get<int>();
  auto next = post(cli, "/api/v1/projects/crash/cycles", cycle_body(numbered("c", committed), committed, kTests));
  ASSERT_TRUE(next);
  EXPECT_EQ(next->status, 201) << next->body;
  EXPECT_EQ(json::parse(next->body)["model_version"], committed + 1);
}

TEST_P(DaemonDurability, ConcurrentReadersAndWritersOnSeveralProjects) {
  Daemon daemon(options());
  constexpr int kProjects = 4;
  constexpr int kCyclesEach = 8;
  constexpr int kTests = 60;
  std::atomic<int> errors{0};
  std::atomic<bool> writing{true};
  std::vector<std::thread> threads;
  for (int p = 0; p < kProjects; ++p) {
    // Two writers per project race on the same cycle ids: each id must be written exactly once.
    for (int w = 0; w < 2; ++w) {
      threads.emplace_back([&, p] {
        auto cli = daemon.client();
        for (int c = 0; c < kCyclesEach; ++c) {
          auto res = post(cli, numbered("/api/v1/projects/proj", p) + "/cycles", cycle_body(numbered("c", c), c + p, kTests));
          if (!res || (res->status != 201 && res->status != 200)) ++errors;
        }
      });
    }
  }
  for (int r = 0; r < 4; ++r) {
    threads.emplace_back([&, r] {
      auto cli = daemon.client();
      qprio::rl::Rng rng(static_cast<std::uint64_t>(r) + 1);
      json tests = json::array();
      for (int k = 0; k < kTests; ++k) tests.push_back(numbered("t", k));
      while (writing) {
        const std::string project = numbered("proj", static_cast<int>(rng.below(kProjects)));
        auto res = post(cli, "/api/v1/projects/" + project + "/prioritize", {{"tests", tests}});
        if (!res || res->status != 200) {
          ++errors;
        } else {
          const json answer = json::parse(res->body);
          if (answer["order"].size() != static_cast<std::size_t>(kTests)) ++errors;
        }
        auto summary = cli.Get("/api/v1/projects/" + project);
        if (!summary || (summary->status != 200 && summary->status != 404)) ++errors;
      }
    });
  }
  for (int i = 0; i < kProjects * 2; ++i) threads[i].join();
  writing = false;
  for (std::size_t i = kProjects * 2; i < threads.size(); ++i) threads[i].join();
  EXPECT_EQ(errors, 0) << daemon.log();

  auto cli = daemon.client();
  for (int p = 0; p < kProjects; ++p) {
    const json summary = get_json(cli, numbered("/api/v1/projects/proj", p));
    EXPECT_EQ(summary["cycles"], kCyclesEach);
    EXPECT_EQ(summary["model_version"], kCyclesEach);
    EXPECT_EQ(summary["tests"], kTests);
  }
  // What is cached equals what was committed: a restart gives the same orders.
  json tests = json::array();
  for (int k = 0; k < kTests; ++k) tests.push_back(numbered("t", k));
  std::vector<json> orders;
  for (int p = 0; p < kProjects; ++p) {
    orders.push_back(json::parse(post(cli, numbered("/api/v1/projects/proj", p) + "/prioritize", {{"tests", tests}})->body));
  }
  daemon.restart();
  auto after = daemon.client();
  for (int p = 0; p < kProjects; ++p) {
    EXPECT_EQ(json::parse(post(after, numbered("/api/v1/projects/proj", p) + "/prioritize", {{"tests", tests}})->body),
              orders[p]);
  }
}

TEST_P(DaemonDurability, SigtermFinishesTheRequestInFlight) {
  Daemon daemon(options());
  std::atomic<int> status{0};
  std::thread slow([&] {
    auto cli = daemon.client();
    // About a second of CPU: still in flight well after the daemon has visibly started on it.
    auto res = cli.Get("/api/v1/benchmarks/taxi?episodes=3000000&eval_episodes=1");
    status = res ? res->status : -1;
  });
  // In flight = the daemon is burning CPU on it (an idle daemon uses next to none). A fixed sleep would
  // signal too early on a loaded machine, before the request was even accepted.
  const long idle = cpu_ticks(daemon.pid());
  const auto give_up = std::chrono::steady_clock::now() + 60s;
  while (cpu_ticks(daemon.pid()) < idle + 10 && std::chrono::steady_clock::now() < give_up) {
    std::this_thread::sleep_for(5ms);
  }
  const int code = daemon.stop(std::chrono::milliseconds(60000));
  slow.join();
  EXPECT_EQ(code, 0) << daemon.log();
  EXPECT_EQ(status, 200) << daemon.log();
}

TEST_P(DaemonDurability, DeletesRacingWithWritesKeepCacheAndStoreInStep) {
  Daemon daemon(options());
  std::atomic<int> errors{0};
  // Writers count their commits; the deleter waits for fresh commits before each delete, so the deletes
  // land between writes however fast or slow the machine is (no sleeps), and it deletes once more after
  // the writers are done: the end state is known.
  std::mutex mutex;
  std::condition_variable progress;
  int commits = 0;
  bool writers_done = false;
  std::vector<std::thread> writers;
  for (int w = 0; w < 2; ++w) {
    writers.emplace_back([&, w] {
      auto cli = daemon.client();
      for (int c = 0; c < 15; ++c) {
        auto res = post(cli, "/api/v1/projects/race/cycles", cycle_body(numbered(w == 0 ? "a" : "b", c), c, 20));
        if (!res || res->status != 201) ++errors;
        std::lock_guard lock(mutex);
        ++commits;
        progress.notify_all();
      }
    });
  }
  int deletes_during_writes = 0;
  std::thread deleter([&] {
    auto cli = daemon.client();
    for (int d = 0; d < 5; ++d) {
      {
        std::unique_lock lock(mutex);
        const int seen = commits;
        progress.wait(lock, [&] { return commits >= seen + 3 || writers_done; });
        if (writers_done) break;
      }
      auto res = cli.Delete("/api/v1/projects/race");
      if (!res || (res->status != 200 && res->status != 404)) ++errors;
      ++deletes_during_writes;
    }
  });
  for (auto& t : writers) t.join();
  {
    std::lock_guard lock(mutex);
    writers_done = true;
    progress.notify_all();
  }
  deleter.join();
  EXPECT_EQ(errors, 0) << daemon.log();
  EXPECT_GE(deletes_during_writes, 1);  // 30 commits, a delete after every 3: the race really ran
  auto cli = daemon.client();
  auto last_delete = cli.Delete("/api/v1/projects/race");
  ASSERT_TRUE(last_delete);
  // 404 only when the deleter's last delete came after the last write; either way it is gone now.
  ASSERT_TRUE(last_delete->status == 200 || last_delete->status == 404) << last_delete->body;
  auto gone = cli.Get("/api/v1/projects/race");
  ASSERT_TRUE(gone);
  EXPECT_EQ(gone->status, 404) << gone->body;

  // After the deletes the cache must not hold a stale model: concurrent writers start from version 0
  // and each cycle is trained exactly once, in commit order.
  std::vector<std::thread> again;
  for (int w = 0; w < 2; ++w) {
    again.emplace_back([&, w] {
      auto c = daemon.client();
      for (int k = 0; k < 5; ++k) {
        auto res = post(c, "/api/v1/projects/race/cycles", cycle_body(numbered(w == 0 ? "after-a" : "after-b", k), k, 20));
        if (!res || res->status != 201) ++errors;
      }
    });
  }
  for (auto& t : again) t.join();
  EXPECT_EQ(errors, 0) << daemon.log();
  auto found = cli.Get("/api/v1/projects/race");
  ASSERT_TRUE(found);
  ASSERT_EQ(found->status, 200) << found->body;
  const json summary = json::parse(found->body);
  EXPECT_EQ(summary.at("cycles"), 10);
  EXPECT_EQ(summary.at("model_version"), 10);
  auto next = post(cli, "/api/v1/projects/race/cycles", cycle_body("final", 99, 20));
  ASSERT_TRUE(next);
  ASSERT_EQ(next->status, 201) << next->body;
  EXPECT_EQ(json::parse(next->body).at("model_version"), 11);
}
