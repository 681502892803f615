// qpriod latency figures over real HTTP on loopback, with the daemon running in this process on a temp
// database (synchronous=FULL, as shipped): POST of a 1,000-test cycle (parse, validate, evaluate,
// train, commit), prioritize of 1,000 and 10,000 tests. Each benchmark reports p50/p90/p99 in ms as
// counters. Throughput and memory under load: bench/daemon_load.sh (wrk).
#include <benchmark/benchmark.h>
#include <httplib.h>
#include <nlohmann/json.hpp>
#include <stdlib.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "core/rl/rng.h"
#include "bench/in_process_daemon.h"
#include "core/util/percentile.h"
#include "server/config.h"
#include "server/daemon.h"
#include "server/logging.h"
#include "server/metrics.h"

namespace {

using nlohmann::json;
using namespace qprio::server;

// One daemon for the whole run, in a temporary directory removed at exit.
qprio::bench::InProcessDaemon& daemon() {
  static qprio::bench::InProcessDaemon instance;
  return instance;
}

// Read timeout 120 s (the shared client's), keep-alive, TCP_NODELAY.
httplib::Client client() { return daemon().client(); }

std::string test_name(int k) { return std::string("org.example.module").append(std::to_string(k % 37)).append(".Test").append(std::to_string(k)); }

// A cycle of n tests where about 2% fail, concentrated on a fragile subset, with stable durations.
json cycle(const std::string& id, int n, qprio::rl::Rng& rng) {
  json results = json::array();
  for (int k = 0; k < n; ++k) {
    const bool fragile = k % 50 == 3;
    const bool failed = fragile ? rng.uniform() < 0.5 : rng.uniform() < 0.005;
    results.push_back({{"test", test_name(k)},
                       {"verdict", failed ? "failed" : "passed"},
                       {"duration", 0.05 + static_cast<double>(k % 97) / 10.0}});
  }
  return {{"cycle", id}, {"results", std::move(results)}};
}

// CPU seconds used by the whole process (daemon workers and the client thread) so far: on a shared,
// loaded machine the wall-clock percentiles include waiting for a core, this does not.
double process_cpu_seconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  auto seconds = [](const timeval& t) { return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_usec) * 1e-6; };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

void report_percentiles(benchmark::State& state, const std::vector<double>& ms) {
  if (ms.empty()) return;
  state.counters["p50_ms"] = qprio::util::percentile(ms, 0.50);
  state.counters["p90_ms"] = qprio::util::percentile(ms, 0.90);
  state.counters["p99_ms"] = qprio::util::percentile(ms, 0.99);
}

void seed_project(const std::string& project, int n, int cycles) {
  auto cli = client();
  qprio::rl::Rng rng(7);
  for (int c = 0; c < cycles; ++c) {
    auto res = cli.Post("/api/v1/projects/" + project + "/cycles", cycle(std::string("seed").append(std::to_string(c)), n, rng).dump(),
                        "application/json");
    if (!res || (res->status != 201 && res->status != 200)) throw std::runtime_error("seeding failed");
  }
}

void BM_PostCycle(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const std::string project = std::string("post").append(std::to_string(n));
  auto cli = client();
  qprio::rl::Rng rng(11);
  std::vector<double> ms;
  int c = 0;
  double cpu_outside_requests = 0.0;
  const double cpu_start = process_cpu_seconds();
  for (auto _ : state) {
    state.PauseTiming();
    const double before_body = process_cpu_seconds();
    const std::string body = cycle(std::string("c").append(std::to_string(c++)), n, rng).dump();
    cpu_outside_requests += process_cpu_seconds() - before_body;
    state.ResumeTiming();
    const auto start = std::chrono::steady_clock::now();
    auto res = cli.Post("/api/v1/projects/" + project + "/cycles", body, "application/json");
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    if (!res || res->status != 201) {
      state.SkipWithError("POST cycles failed");
      break;
    }
  }
  report_percentiles(state, ms);
  if (!ms.empty()) {
    state.counters["cpu_ms_per_post"] = (process_cpu_seconds() - cpu_start - cpu_outside_requests) * 1e3 / static_cast<double>(ms.size());
  }
}
BENCHMARK(BM_PostCycle)->Arg(1000)->Iterations(200)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Prioritize(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const std::string project = std::string("prio").append(std::to_string(n));
  seed_project(project, n, 10);
  json tests = json::array();
  for (int k = 0; k < n; ++k) tests.push_back(test_name(k));
  const std::string body = json{{"tests", tests}}.dump();
  auto cli = client();
  std::vector<double> ms;
  const double cpu_start = process_cpu_seconds();
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    auto res = cli.Post("/api/v1/projects/" + project + "/prioritize", body, "application/json");
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    if (!res || res->status != 200) {
      state.SkipWithError("prioritize failed");
      break;
    }
  }
  report_percentiles(state, ms);
  if (!ms.empty()) state.counters["cpu_ms_per_request"] = (process_cpu_seconds() - cpu_start) * 1e3 / static_cast<double>(ms.size());
}
BENCHMARK(BM_Prioritize)->Arg(1000)->Arg(10000)->Iterations(100)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
