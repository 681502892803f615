// Several qpriod replicas on one PostgreSQL database: concurrent writers posting one project's cycles
// alternately to two replicas (every cycle trained once, in commit order; both replicas then serve the
// same order), the same cycle posted to both at once (recorded once), kill -9 of a replica mid-stream
// (no acknowledged cycle lost, the other keeps answering), and PostgreSQL stopped under a daemon
// (503 not_ready while it is down, the daemon stays up and serves again when it is back).
// ctest-label: slow
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/api_calls.h"
#include "tests/support/daemon.h"
#include "tests/support/postgres_cluster.h"

using nlohmann::json;
using qprio::testing::Daemon;
using qprio::testing::DaemonBackend;
using qprio::testing::DaemonOptions;
using qprio::testing::post;
using qprio::testing::PostgresCluster;

namespace {

using namespace std::chrono_literals;

constexpr int kTests = 16;

std::string numbered(const char* prefix, int i) { return std::string(prefix).append(std::to_string(i)); }

// Cycle `c`: test k takes part unless (k + c) % 4 == 0, and fails when (k * 5 + c) % 7 == 0.
bool takes_part(int k, int c) { return (k + c) % 4 != 0; }

json cycle_body(int c) {
  json results = json::array();
  for (int k = 0; k < kTests; ++k) {
    if (!takes_part(k, c)) continue;
    const bool failed = (k * 5 + c) % 7 == 0;
    results.push_back({{"test", numbered("t", k)}, {"verdict", failed ? "failed" : "passed"}, {"duration", 0.5 + k % 3}});
  }
  return {{"cycle", numbered("c", c)}, {"results", std::move(results)}};
}

json get_json(httplib::Client& cli, const std::string& path) {
  auto res = cli.Get(path);
  EXPECT_TRUE(res) << path;
  if (!res) return json();
  EXPECT_EQ(res->status, 200) << path << " " << res->body;
  return json::parse(res->body);
}

json all_tests() {
  json names = json::array();
  for (int k = 0; k < kTests; ++k) names.push_back(numbered("t", k));
  return names;
}

TEST(DaemonReplicas, EightWritersThroughTwoReplicasTrainEveryCycleOnceInCommitOrder) {
  Daemon first(DaemonOptions::on(DaemonBackend::postgres));
  Daemon second(DaemonOptions::replica_of(first.db()));
  constexpr int kWriters = 8, kCycles = 400;
  std::atomic<int> next{0}, created{0}, not_created{0};
  std::mutex mutex;
  std::vector<std::string> failures;
  std::vector<std::thread> writers;
  for (int w = 0; w < kWriters; ++w) {
    writers.emplace_back([&, w] {
      auto clients = std::vector<httplib::Client>{};
      clients.push_back(first.client());
      clients.push_back(second.client());
      for (auto& cli : clients) cli.set_read_timeout(30, 0);
      for (int i = 0;; ++i) {
        const int c = next++;
        if (c >= kCycles) break;
        auto res = post(clients[(w + i) % 2], "/api/v1/projects/shared/cycles", cycle_body(c));
        if (res && res->status == 201) {
          ++created;
        } else {
          ++not_created;
          std::lock_guard lock(mutex);
          failures.push_back(res ? std::to_string(res->status) + " " + res->body : "no answer");
        }
      }
    });
  }
  for (auto& t : writers) t.join();
  // No cycle was refused as trained from a stale model: the replicas took turns instead.
  EXPECT_EQ(created.load(), kCycles);
  EXPECT_EQ(not_created.load(), 0) << (failures.empty() ? "" : failures.front());

  for (Daemon* replica : {&first, &second}) {
    auto cli = replica->client();
    const json summary = get_json(cli, "/api/v1/projects/shared");
    EXPECT_EQ(summary["cycles"], kCycles);
    EXPECT_EQ(summary["model_version"], kCycles);
  }
  // Every cycle recorded once, and the per-test run counts are exactly the posted results.
  auto cli = second.client();
  const json evaluation = get_json(cli, "/api/v1/projects/shared/evaluation?limit=10000");
  ASSERT_EQ(evaluation["cycles"].size(), static_cast<std::size_t>(kCycles));
  std::map<std::string, int> seen;
  for (const auto& row : evaluation["cycles"]) ++seen[row["cycle"].get<std::string>()];
  EXPECT_EQ(seen.size(), static_cast<std::size_t>(kCycles));
  std::map<std::string, int> expected_runs;
  for (int c = 0; c < kCycles; ++c) {
    for (int k = 0; k < kTests; ++k) {
      if (takes_part(k, c)) ++expected_runs[numbered("t", k)];
    }
  }
  const json tests = get_json(cli, "/api/v1/projects/shared/tests?limit=1000");
  ASSERT_EQ(tests["tests"].size(), static_cast<std::size_t>(kTests));
  for (const auto& t : tests["tests"]) {
    EXPECT_EQ(t["runs"].get<int>(), expected_runs[t["test"].get<std::string>()]) << t["test"];
  }
  // Both replicas serve the same order from the latest model.
  const json request = {{"tests", all_tests()}};
  auto a = first.client(), b = second.client();
  const auto order_a = post(a, "/api/v1/projects/shared/prioritize", request);
  const auto order_b = post(b, "/api/v1/projects/shared/prioritize", request);
  ASSERT_TRUE(order_a && order_b);
  ASSERT_EQ(order_a->status, 200);
  ASSERT_EQ(order_b->status, 200);
  EXPECT_EQ(json::parse(order_a->body)["order"], json::parse(order_b->body)["order"]);
  EXPECT_EQ(json::parse(order_a->body)["model_version"], kCycles);
  EXPECT_EQ(json::parse(order_b->body)["model_version"], kCycles);
}

TEST(DaemonReplicas, AReplicaServesWhatAnotherCommittedMeanwhile) {
  Daemon first(DaemonOptions::on(DaemonBackend::postgres));
  Daemon second(DaemonOptions::replica_of(first.db()));
  auto a = first.client(), b = second.client();
  const json request = {{"tests", all_tests()}};
  for (int c = 0; c < 6; ++c) {
    ASSERT_EQ(post(a, "/api/v1/projects/p/cycles", cycle_body(c))->status, 201);
    // The second replica cached the model at its previous answer: it must notice the new one.
    const auto res = post(b, "/api/v1/projects/p/prioritize", request);
    ASSERT_TRUE(res);
    EXPECT_EQ(json::parse(res->body)["model_version"], c + 1);
  }
  // A delete through one replica is seen by the other.
  ASSERT_EQ(a.Delete("/api/v1/projects/p")->status, 200);
  EXPECT_EQ(json::parse(post(b, "/api/v1/projects/p/prioritize", request)->body)["model_version"], 0);
  EXPECT_EQ(b.Get("/api/v1/projects/p")->status, 404);
}

TEST(DaemonReplicas, TheSameCyclePostedToBothReplicasAtOnceIsRecordedOnce) {
  Daemon first(DaemonOptions::on(DaemonBackend::postgres));
  Daemon second(DaemonOptions::replica_of(first.db()));
  for (int c = 0; c < 10; ++c) {
    std::atomic<int> created{0}, replayed{0}, other{0};
    std::vector<std::thread> posters;
    for (Daemon* replica : {&first, &second, &first, &second}) {
      posters.emplace_back([&, replica] {
        auto cli = replica->client();
        const auto res = post(cli, "/api/v1/projects/twice/cycles", cycle_body(c));
        if (res && res->status == 201) {
          ++created;
        } else if (res && res->status == 200) {
          ++replayed;
        } else {
          ++other;
        }
      });
    }
    for (auto& t : posters) t.join();
    EXPECT_EQ(created.load(), 1) << "cycle " << c;
    EXPECT_EQ(replayed.load(), 3) << "cycle " << c;
    EXPECT_EQ(other.load(), 0) << "cycle " << c;
  }
  auto cli = first.client();
  const json summary = get_json(cli, "/api/v1/projects/twice");
  EXPECT_EQ(summary["cycles"], 10);
  EXPECT_EQ(summary["model_version"], 10);
}

TEST(DaemonReplicas, KillNineOfAReplicaMidStreamLosesNoAcknowledgedCycleAndTheOtherKeepsAnswering) {
  Daemon doomed(DaemonOptions::on(DaemonBackend::postgres));
  Daemon survivor(DaemonOptions::replica_of(doomed.db()));
  std::mutex mutex;
  std::vector<std::pair<int, std::string>> acknowledged;
  std::atomic<int> acks{0};
  std::atomic<bool> writer_done{false};
  std::atomic<int> next_cycle{0};
  std::thread writer([&] {
    auto cli = doomed.client();
    for (int c = 0; c < 1000; ++c) {
      next_cycle = c;
      auto res = post(cli, "/api/v1/projects/crash/cycles", cycle_body(c));
      if (!res) break;  // the replica died under us
      if (res->status == 201) {
        std::lock_guard lock(mutex);
        acknowledged.emplace_back(c, res->body);
        ++acks;
      }
    }
    writer_done = true;
  });
  while (acks < 8 && !writer_done) std::this_thread::sleep_for(2ms);
  doomed.kill9();
  writer.join();
  ASSERT_GE(acknowledged.size(), 8u);

  // The survivor has every acknowledged cycle, answers their retries with the original bodies and
  // takes over the stream (the one in flight at the kill may or may not have committed).
  auto cli = survivor.client();
  const json summary = get_json(cli, "/api/v1/projects/crash");
  const auto acked = static_cast<int>(acknowledged.size());
  EXPECT_GE(summary["cycles"].get<int>(), acked);
  EXPECT_LE(summary["cycles"].get<int>(), acked + 1);
  EXPECT_EQ(summary["model_version"], summary["cycles"]);
  for (const auto& [c, body] : acknowledged) {
    auto retry = post(cli, "/api/v1/projects/crash/cycles", cycle_body(c));
    ASSERT_TRUE(retry);
    EXPECT_EQ(retry->status, 200) << "cycle " << c;
    EXPECT_EQ(json::parse(retry->body), json::parse(body)) << "cycle " << c;
  }
  for (int c = next_cycle; c < next_cycle + 5; ++c) {
    auto res = post(cli, "/api/v1/projects/crash/cycles", cycle_body(c));
    ASSERT_TRUE(res);
    EXPECT_TRUE(res->status == 201 || res->status == 200) << res->status << " " << res->body;
  }
  const json after = get_json(cli, "/api/v1/projects/crash");
  EXPECT_EQ(after["model_version"], after["cycles"]);
}

// Runs `request` until it answers 200 or `attempts` are used up; the attempts it took, 0 for never.
template <typename Request>
int attempts_until_ok(Request request, int attempts) {
  for (int i = 1; i <= attempts; ++i) {
    if (request()) return i;
    std::this_thread::sleep_for(100ms);
  }
  return 0;
}

TEST(DaemonReplicas, StoppingPostgresGives503WhileItIsDownAndTheDaemonRecoversByItself) {
  Daemon daemon(DaemonOptions::on(DaemonBackend::postgres));
  auto cli = daemon.client();
  ASSERT_EQ(post(cli, "/api/v1/projects/p/cycles", cycle_body(0))->status, 201);
  ASSERT_EQ(cli.Get("/readyz")->status, 200);

  PostgresCluster::shared().stop();
  for (int c = 1; c <= 3; ++c) {
    const auto res = post(cli, "/api/v1/projects/p/cycles", cycle_body(c));
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 503) << res->body;
    EXPECT_EQ(json::parse(res->body)["error"]["code"], "not_ready");
  }
  const auto ready = cli.Get("/readyz");
  ASSERT_TRUE(ready);
  EXPECT_EQ(ready->status, 503);
  const auto read = cli.Get("/api/v1/projects/p");
  ASSERT_TRUE(read);
  EXPECT_EQ(read->status, 503) << read->body;
  EXPECT_EQ(cli.Get("/healthz")->status, 200);  // alive, only not ready
  EXPECT_TRUE(daemon.running());

  PostgresCluster::shared().start();
  // The pool notices the closed connections without a failed request and reconnects: the first call
  // after the server is back succeeds. (Polled with a generous bound so a slow machine cannot fail
  // this; the daemon needs no retry interval of its own.)
  const int ready_after = attempts_until_ok([&] {
    const auto res = cli.Get("/readyz");
    return res && res->status == 200;
  }, 300);
  EXPECT_EQ(ready_after, 1);
  const int posted_after = attempts_until_ok([&] {
    const auto res = post(cli, "/api/v1/projects/p/cycles", cycle_body(1));
    return res && res->status == 201;
  }, 300);
  EXPECT_EQ(posted_after, 1);
  const json summary = get_json(cli, "/api/v1/projects/p");
  EXPECT_EQ(summary["cycles"], 2);
  EXPECT_EQ(summary["model_version"], 2);
}

}  // namespace
