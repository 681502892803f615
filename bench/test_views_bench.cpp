// Latency of the per-test and flaky endpoints over real HTTP on loopback, for a project seeded through
// the API with T tests x C cycles (default 10,000 x 1,000; synchronous=FULL): about 2% failures on a
// fragile subset, 1% of the tests flaky (reruns that disagree, 3% of their runs), and every tenth cycle
// a rerun of the previous cycle's revision. Then R requests (default 200) per endpoint:
//   GET tests (default sort and limit 100), GET tests?sort=failure_rate&limit=10000 (every test),
//   GET tests/{test}, GET flaky (window 100), GET flaky?window=1000.
// Prints p50/p90/p99 in ms and the CPU time per request of the whole process.
//   build/bin/test_views_bench [tests] [cycles] [requests]
#include <httplib.h>
#include <nlohmann/json.hpp>
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include "bench/in_process_daemon.h"
#include "core/rl/rng.h"
#include "core/util/percentile.h"

namespace {

using nlohmann::json;

double process_cpu_seconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  auto seconds = [](const timeval& t) { return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_usec) * 1e-6; };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

std::string test_name(int k) {
  return std::string("org.example.module").append(std::to_string(k % 37)).append(".Test").append(std::to_string(k));
}

}  // namespace

int main(int argc, char** argv) {
  const int tests = argc > 1 ? std::atoi(argv[1]) : 10000;
  const int cycles = argc > 2 ? std::atoi(argv[2]) : 1000;
  const int requests = argc > 3 ? std::atoi(argv[3]) : 200;
  qprio::bench::InProcessDaemon daemon;
  auto cli = daemon.client();
  qprio::rl::Rng rng(17);
  const auto seed_start = std::chrono::steady_clock::now();
  std::string revision = "rev0";
  for (int c = 0; c < cycles; ++c) {
    if (c % 10 != 9) revision = std::string("rev").append(std::to_string(c));  // every tenth cycle reruns a commit
    json results = json::array();
    for (int k = 0; k < tests; ++k) {
      const bool fragile = k % 50 == 3;
      const bool flaky_test = k % 100 == 11;
      const bool flaky_now = flaky_test && rng.uniform() < 0.03;
      const bool failed = fragile ? rng.uniform() < 0.5 : (flaky_test ? rng.uniform() < 0.05 : rng.uniform() < 0.002);
      json r = {{"test", test_name(k)}, {"verdict", failed ? "failed" : "passed"}, {"duration", 0.05 + (k % 97) / 10.0}};
      if (flaky_now) r["flaky"] = true;
      results.push_back(std::move(r));
    }
    const json body = {{"cycle", std::string("c").append(std::to_string(c))}, {"revision", revision}, {"results", results}};
    auto res = cli.Post("/api/v1/projects/big/cycles", body.dump(), "application/json");
    if (!res || res->status != 201) {
      std::cerr << "seeding failed at cycle " << c << "\n";
      return 1;
    }
    if (c % 100 == 99) std::cerr << "seeded " << c + 1 << " cycles\n";
  }
  const double seed_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - seed_start).count();
  const std::vector<std::pair<std::string, std::string>> endpoints = {
      {"tests (limit 100)", "/api/v1/projects/big/tests"},
      {"tests?sort=failure_rate&limit=10000", "/api/v1/projects/big/tests?sort=failure_rate&limit=10000"},
      {"tests/{test}", "/api/v1/projects/big/tests/" + test_name(311)},
      {"flaky (window 100)", "/api/v1/projects/big/flaky"},
      {"flaky?window=1000", "/api/v1/projects/big/flaky?window=1000"},
  };
  json report = {{"tests", tests}, {"cycles", cycles}, {"requests", requests}, {"seed_seconds", seed_seconds}};
  for (const auto& [label, path] : endpoints) {
    std::vector<double> ms;
    std::size_t bytes = 0;
    const double cpu0 = process_cpu_seconds();
    for (int i = 0; i < requests; ++i) {
      const auto start = std::chrono::steady_clock::now();
      auto res = cli.Get(path);
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
      if (!res || res->status != 200) {
        std::cerr << label << " failed\n";
        return 1;
      }
      bytes = res->body.size();
    }
    const double cpu_ms = (process_cpu_seconds() - cpu0) * 1e3 / requests;
    report["endpoints"][label] = {{"p50_ms", qprio::util::percentile(ms, 0.5)},
                                  {"p90_ms", qprio::util::percentile(ms, 0.9)},
                                  {"p99_ms", qprio::util::percentile(ms, 0.99)},
                                  {"cpu_ms_per_request", cpu_ms},
                                  {"body_bytes", bytes}};
  }
  std::cout << report.dump(2) << "\n";
  return 0;
}
