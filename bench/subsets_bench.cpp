// Subset latencies over real HTTP on loopback, the daemon in this process on a temp SQLite database
// (synchronous=FULL, as shipped): prioritize with a confidence target on a project of 1,000 failing
// cycles x 1,000 tests (goal: p50 under 10 ms), beside the same prioritize without a subset, and
// GET .../subsets at 1,000 failing cycles x 10,000 tests (goal: within 50 ms). Every seeded cycle fails
// (1% of its tests, seeded), so each read walks the full 1,000 cycles' detection points. Seeding posts
// real cycles (the 10,000-test project takes a few minutes). Reports p50/p90/p99 in ms as counters.
// Run: build/bin/subsets_bench [--benchmark_filter=...]
#include <benchmark/benchmark.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench/in_process_daemon.h"
#include "core/rl/rng.h"
#include "core/util/percentile.h"

namespace {

using nlohmann::json;

qprio::bench::InProcessDaemon& daemon() {
  static qprio::bench::InProcessDaemon instance;
  return instance;
}

std::string test_name(int k) { return std::string("pkg.module").append(std::to_string(k % 50)).append(".Test").append(std::to_string(k)); }

// `cycles` failing cycles of `tests` tests each: 1% of the tests fail (at least one), durations fixed per test.
void seed(const std::string& project, int tests, int cycles) {
  auto cli = daemon().client();
  qprio::rl::Rng rng(20260301);
  std::vector<double> durations;
  for (int k = 0; k < tests; ++k) durations.push_back(0.05 + static_cast<double>(rng.below(2000)) / 100.0);
  for (int c = 0; c < cycles; ++c) {
    std::string body = std::string(R"({"cycle":"c)").append(std::to_string(c)).append(R"(","results":[)");
    const int failing = std::max(1, tests / 100);
    std::vector<char> fails(static_cast<std::size_t>(tests), 0);
    for (int f = 0; f < failing; ++f) fails[rng.below(static_cast<std::uint64_t>(tests / 5))] = 1;  // the fragile fifth
    for (int k = 0; k < tests; ++k) {
      if (k > 0) body += ',';
      body.append(R"({"test":")").append(test_name(k)).append(R"(","verdict":")")
          .append(fails[static_cast<std::size_t>(k)] ? "failed" : "passed").append(R"(","duration":)")
          .append(std::to_string(durations[static_cast<std::size_t>(k)])).append("}");
    }
    body += "]}";
    const auto res = cli.Post("/api/v1/projects/" + project + "/cycles", body, "application/json");
    if (!res || res->status != 201) throw std::runtime_error("seeding failed at cycle " + std::to_string(c));
  }
}

void report(benchmark::State& state, const std::vector<double>& ms) {
  state.counters["p50_ms"] = qprio::util::percentile(ms, 0.5);
  state.counters["p90_ms"] = qprio::util::percentile(ms, 0.9);
  state.counters["p99_ms"] = qprio::util::percentile(ms, 0.99);
}

template <class Request>
void measure(benchmark::State& state, Request&& request) {
  std::vector<double> ms;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    const auto res = request();
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    if (!res || res->status != 200) {
      state.SkipWithError("request failed");
      return;
    }
  }
  report(state, ms);
}

const std::string& prioritize_project() {
  static const std::string project = [] {
    seed("conf1000", 1000, 1000);
    return std::string("conf1000");
  }();
  return project;
}

std::string prioritize_body(const json& extra) {
  json body = extra;
  json tests = json::array();
  for (int k = 0; k < 1000; ++k) tests.push_back(test_name(k));
  body["tests"] = std::move(tests);
  return body.dump();
}

void BM_PrioritizeConfidence(benchmark::State& state) {
  const std::string& project = prioritize_project();
  const std::string body = prioritize_body({{"confidence", 0.9}, {"confidence_cycles", state.range(0)}});
  auto cli = daemon().client();
  const auto first = cli.Post("/api/v1/projects/" + project + "/prioritize", body, "application/json");
  if (first && first->status == 200) {
    const json answer = json::parse(first->body);
    state.counters["selected"] = answer["selected"].get<double>();
    state.counters["share"] = answer["subset"]["share"].get<double>();
  }
  measure(state, [&] { return cli.Post("/api/v1/projects/" + project + "/prioritize", body, "application/json"); });
}
BENCHMARK(BM_PrioritizeConfidence)->Arg(50)->Arg(1000)->Iterations(200)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_PrioritizePlain(benchmark::State& state) {
  const std::string& project = prioritize_project();
  const std::string body = prioritize_body(json::object());
  auto cli = daemon().client();
  measure(state, [&] { return cli.Post("/api/v1/projects/" + project + "/prioritize", body, "application/json"); });
}
BENCHMARK(BM_PrioritizePlain)->Iterations(200)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Subsets(benchmark::State& state) {
  const int tests = static_cast<int>(state.range(0));
  const std::string project = std::string("subsets").append(std::to_string(tests));
  static bool seeded[2] = {false, false};
  bool& done = seeded[tests == 1000 ? 0 : 1];
  if (!done) {
    seed(project, tests, 1000);
    done = true;
  }
  auto cli = daemon().client();
  const std::string path = "/api/v1/projects/" + project + "/subsets?cycles=1000&shares=0.05,0.1,0.2,0.3,0.5";
  measure(state, [&] { return cli.Get(path); });
}
BENCHMARK(BM_Subsets)->Arg(1000)->Arg(10000)->Iterations(100)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
