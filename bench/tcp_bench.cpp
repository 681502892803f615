// Train and rank cost of the pairwise agent on 1,000 and 10,000-test cycles.
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "core/rl/rng.h"
#include "core/tcp/prioritizer.h"

namespace {

using qprio::tcp::MergedResult;
using qprio::tcp::Prioritizer;

std::vector<std::string> suite(std::size_t n) {
  std::vector<std::string> names;
  names.reserve(n);
  for (std::size_t i = 0; i < n; ++i) names.push_back("pkg.Test" + std::to_string(i));
  return names;
}

std::vector<MergedResult> cycle(const std::vector<std::string>& names, qprio::rl::Rng& rng) {
  std::vector<MergedResult> out;
  out.reserve(names.size());
  for (std::size_t i = 0; i < names.size(); ++i) {
    MergedResult r;
    r.test = names[i];
    r.attempts = 1;
    r.verdict = (rng.uniform() < (i % 20 == 0 ? 0.5 : 0.02)) ? qprio::tcp::Verdict::failed : qprio::tcp::Verdict::passed;
    r.duration = 0.01 * static_cast<double>(1 + (i * 7919) % 1000);
    out.push_back(std::move(r));
  }
  return out;
}

// A prioritizer with some history, so ranking walks learned states rather than the cold-start path.
Prioritizer warmed(const std::vector<std::string>& names, qprio::rl::Rng& rng) {
  Prioritizer p;
  for (int c = 0; c < 5; ++c) p.learn(cycle(names, rng));
  return p;
}

void BM_Learn(benchmark::State& state) {
  const auto names = suite(static_cast<std::size_t>(state.range(0)));
  qprio::rl::Rng rng(1);
  Prioritizer p = warmed(names, rng);
  const auto c = cycle(names, rng);
  for (auto _ : state) {
    state.PauseTiming();
    Prioritizer copy = p;
    state.ResumeTiming();
    benchmark::DoNotOptimize(copy.learn(c));
  }
}

void BM_Rank(benchmark::State& state) {
  const auto names = suite(static_cast<std::size_t>(state.range(0)));
  qprio::rl::Rng rng(2);
  const Prioritizer p = warmed(names, rng);
  for (auto _ : state) benchmark::DoNotOptimize(p.rank(names));
}

BENCHMARK(BM_Learn)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Rank)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
