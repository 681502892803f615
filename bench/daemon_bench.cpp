// qpriod latency figures over real HTTP on loopback, with the daemon running in this process on a temp
// SQLite database (synchronous=FULL, as shipped) or, with --db URI, on that PostgreSQL database: POST
// of a 1,000-test cycle (parse, validate, evaluate, train, commit), prioritize of 1,000 and 10,000
// tests (on PostgreSQL: served from the cache after the stored-version check), the same POST with 100
// changed files against the same without (BM_PostCycleChangedFiles, ratio p50_vs_without) and
// prioritize of 10,000 tests with 1,000 changed files (BM_PrioritizeChangedFiles), and the write throughput
// of 8 writers posting one project's cycles (on PostgreSQL: alternately to two replicas on the same
// database). Each latency benchmark reports p50/p90/p99 in ms as counters. Throughput and memory
// under load: bench/daemon_load.sh (wrk).
// Run: build/bin/daemon_bench [--db postgresql://...] [--benchmark_filter=...]; bench/postgres_cluster.sh
// starts a local PostgreSQL 15 with synchronous_commit=on for it.
#include <benchmark/benchmark.h>
#include <httplib.h>
#include <nlohmann/json.hpp>
#include <stdlib.h>
#include <sys/resource.h>

#include <algorithm>
#include <atomic>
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
#include "server/runtime/config.h"
#include "server/runtime/daemon.h"
#include "server/runtime/logging.h"
#include "server/runtime/metrics.h"
#include "server/store/store.h"

namespace {

using nlohmann::json;
using namespace qprio::server;

// --db: empty for a SQLite file in a temporary directory.
std::string& db_flag() {
  static std::string db;
  return db;
}

bool on_postgres() { return qprio::store::is_postgres_uri(db_flag()); }

// One daemon for the whole run (its temporary directory removed at exit).
qprio::bench::InProcessDaemon& daemon() {
  static qprio::bench::InProcessDaemon instance(db_flag());
  return instance;
}

// A second replica on the same PostgreSQL database (the SQLite daemon has none).
qprio::bench::InProcessDaemon& second_replica() {
  static qprio::bench::InProcessDaemon instance(db_flag());
  return instance;
}

// Project names unique to this run, so a run on a database used before starts afresh.
std::string run_project(const std::string& name) {
  static const std::string run = std::to_string(std::chrono::system_clock::now().time_since_epoch().count());
  return name + "-" + run;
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
  const std::string project = run_project(std::string("post").append(std::to_string(n)));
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
  const std::string project = run_project(std::string("prio").append(std::to_string(n)));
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

// ---- changed files (issue 21) ----

// `count` distinct repository paths from a pool of 3,700 (37 modules x 100 files), named like the
// tests' modules so some share a test's stem.
json changed_files(int count, qprio::rl::Rng& rng) {
  std::vector<int> picked;
  while (static_cast<int>(picked.size()) < count) {
    const int f = static_cast<int>(rng.uniform() * 3700.0) % 3700;
    if (std::find(picked.begin(), picked.end(), f) == picked.end()) picked.push_back(f);
  }
  json files = json::array();
  for (const int f : picked)
    files.push_back(std::string("src/org/example/module").append(std::to_string(f % 37)).append("/File").append(std::to_string(f / 37)).append(".java"));
  return files;
}

// p50 of the POST without changed files, for the ratio the run with them reports.
double& post_without_changes_p50() {
  static double p50 = 0.0;
  return p50;
}

// POST of an n-test cycle carrying `changes` changed files (0: none), each cycle's files drawn afresh, on
// a project whose earlier cycles carried as many: parse, validate, evaluate (ranked with the change, one
// merge also deciding change_moved_order), train with the change signals, learn the evidence and commit
// its blob. QPRIO_BENCH_LOG=debug logs each cycle's stage timings (bench/in_process_daemon.h).
void BM_PostCycleChangedFiles(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int changes = static_cast<int>(state.range(1));
  const std::string project =
      run_project(std::string("postchanges").append(std::to_string(n)).append("-").append(std::to_string(changes)));
  auto cli = client();
  qprio::rl::Rng rng(11), files_rng(23);
  std::vector<double> ms;
  int c = 0;
  for (auto _ : state) {
    state.PauseTiming();
    json body = cycle(std::string("c").append(std::to_string(c++)), n, rng);
    if (changes > 0) body["changed_files"] = changed_files(changes, files_rng);
    const std::string text = body.dump();
    state.ResumeTiming();
    const auto start = std::chrono::steady_clock::now();
    auto res = cli.Post("/api/v1/projects/" + project + "/cycles", text, "application/json");
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    if (!res || res->status != 201) {
      state.SkipWithError("POST cycles failed");
      break;
    }
  }
  report_percentiles(state, ms);
  if (ms.empty()) return;
  const double p50 = qprio::util::percentile(ms, 0.50);
  if (changes == 0) {
    post_without_changes_p50() = p50;
  } else if (post_without_changes_p50() > 0.0) {
    state.counters["p50_vs_without"] = p50 / post_without_changes_p50();  // target: within 1.25
  }
}
// Without first: the run with changed files reports its p50 against it.
BENCHMARK(BM_PostCycleChangedFiles)->Args({1000, 0})->Args({1000, 100})->Iterations(200)->Unit(benchmark::kMillisecond)->UseRealTime();

// Prioritize of n tests with `changes` changed files (target p50 < 20 ms for 10,000 with 1,000), on a
// project of 10 cycles that carried 100 changed files each (so the evidence has keys and links to read).
void BM_PrioritizeChangedFiles(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int changes = static_cast<int>(state.range(1));
  const std::string project = run_project(std::string("priochanges").append(std::to_string(n)));
  {
    auto cli = client();
    qprio::rl::Rng rng(7), files_rng(29);
    for (int c = 0; c < 10; ++c) {
      json body = cycle(std::string("seed").append(std::to_string(c)), n, rng);
      body["changed_files"] = changed_files(100, files_rng);
      auto res = cli.Post("/api/v1/projects/" + project + "/cycles", body.dump(), "application/json");
      if (!res || res->status != 201) {
        state.SkipWithError("seeding failed");
        return;
      }
    }
  }
  json tests = json::array();
  for (int k = 0; k < n; ++k) tests.push_back(test_name(k));
  qprio::rl::Rng files_rng(31);
  const std::string body = json{{"tests", tests}, {"changed_files", changed_files(changes, files_rng)}}.dump();
  auto cli = client();
  std::vector<double> ms;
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
}
BENCHMARK(BM_PrioritizeChangedFiles)->Args({10000, 1000})->Iterations(100)->Unit(benchmark::kMillisecond)->UseRealTime();

// 8 writers post distinct cycles of one project of n tests: on PostgreSQL alternately to two replicas
// (every cycle trained once, the replicas taking turns through the project lock), on SQLite to the one
// daemon. Reports committed cycles per second.
void BM_ConcurrentWriters(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  constexpr int kWriters = 8, kCyclesEach = 25;
  int round = 0;
  for (auto _ : state) {
    const std::string project = run_project(std::string("writers").append(std::to_string(round++)));
    std::atomic<int> failed{0};
    std::vector<std::thread> writers;
    for (int w = 0; w < kWriters; ++w) {
      writers.emplace_back([&, w] {
        auto first = daemon().client();
        auto second = on_postgres() ? second_replica().client() : daemon().client();
        qprio::rl::Rng rng(static_cast<std::uint64_t>(100 + w));
        for (int i = 0; i < kCyclesEach; ++i) {
          auto& cli = (w + i) % 2 == 0 ? first : second;
          const std::string id = std::string("w").append(std::to_string(w)).append("-").append(std::to_string(i));
          auto res = cli.Post("/api/v1/projects/" + project + "/cycles", cycle(id, n, rng).dump(), "application/json");
          if (!res || res->status != 201) ++failed;
        }
      });
    }
    for (auto& t : writers) t.join();
    if (failed > 0) {
      state.SkipWithError("a concurrent POST was not created");
      break;
    }
  }
  state.SetLabel(on_postgres() ? "two replicas, PostgreSQL" : "one daemon, SQLite");
  state.counters["cycles_per_s"] =
      benchmark::Counter(static_cast<double>(kWriters * kCyclesEach) * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ConcurrentWriters)->Arg(1000)->Iterations(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

// --db URI (or --db=URI) is ours; everything else goes to Google Benchmark.
int main(int argc, char** argv) {
  std::vector<char*> rest;
  for (int i = 0; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--db" && i + 1 < argc) {
      db_flag() = argv[++i];
    } else if (arg.rfind("--db=", 0) == 0) {
      db_flag() = arg.substr(5);
    } else {
      rest.push_back(argv[i]);
    }
  }
  int rest_count = static_cast<int>(rest.size());
  benchmark::Initialize(&rest_count, rest.data());
  if (benchmark::ReportUnrecognizedArguments(rest_count, rest.data())) return 1;
  benchmark::AddCustomContext("db", on_postgres() ? qprio::store::redacted_db(db_flag()) : "SQLite, temporary file");
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
