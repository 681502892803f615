// Storage benchmarks: committing a cycle in one transaction with reused prepared statements versus
// the naive row-by-row path (one transaction and one prepare per row), the daemon's reads, one
// retention step and a backup.
// Run: build/bin/store_bench [--benchmark_filter=...]. Uses a temporary directory under TMPDIR.
#include <benchmark/benchmark.h>

#include <memory>
#include <string>

#include "server/store/backup.h"
#include "server/store/connection.h"
#include "server/store/row_by_row_writer.h"
#include "server/store/store.h"
#include "tests/store_fixture.h"

namespace {

using qprio::store::Store;
using qprio::store::StoreOptions;
using qprio::store::Synchronous;
using qprio::testing::make_cycle;
using qprio::testing::numbered;
using qprio::testing::TempDir;

StoreOptions with_sync(Synchronous sync) {
  StoreOptions options;
  options.synchronous = sync;
  return options;
}

Synchronous sync_arg(std::int64_t arg) { return arg == 0 ? Synchronous::normal : Synchronous::full; }
const char* sync_label(std::int64_t arg) { return arg == 0 ? "synchronous=NORMAL" : "synchronous=FULL"; }

// Steady state: the same tests every cycle, so tests and features are upserts of existing rows.
void BM_CommitCycle(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  TempDir dir;
  Store store(dir.file("bench.db"), with_sync(sync_arg(state.range(1))));
  // Built before timing: only the store's work is measured. The id changes each iteration.
  auto cycle = make_cycle("bench", "warm", n, 1);
  store.commit_cycle(cycle);
  std::uint64_t k = 0;
  for (auto _ : state) {
    cycle.cycle_id = numbered("c", ++k);
    benchmark::DoNotOptimize(store.commit_cycle(cycle));
  }
  state.SetLabel(sync_label(state.range(1)));
  state.counters["rows_per_s"] = benchmark::Counter(static_cast<double>(2 * n * state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_CommitCycle)
    ->ArgsProduct({{100, 1000, 10000}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_CommitRowByRow(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  TempDir dir;
  { Store migrate_only(dir.file("bench.db")); }
  qprio::store::ConnectionOptions options;
  options.synchronous = sync_arg(state.range(1));
  qprio::store::Connection connection(dir.file("bench.db"), options);
  auto cycle = make_cycle("bench", "warm", n, 1);
  qprio::store::write_cycle_row_by_row(connection, cycle);
  std::uint64_t k = 0;
  for (auto _ : state) {
    cycle.cycle_id = numbered("c", ++k);
    qprio::store::write_cycle_row_by_row(connection, cycle);
  }
  state.SetLabel(sync_label(state.range(1)));
  state.counters["rows_per_s"] = benchmark::Counter(static_cast<double>(2 * n * state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_CommitRowByRow)
    ->ArgsProduct({{100, 1000}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);

// A project with `cycles` committed cycles of 1,000 tests, for the read benchmarks.
struct ReadFixture {
  explicit ReadFixture(std::size_t cycles) : store(dir.file("bench.db"), with_sync(Synchronous::normal)) {
    for (std::size_t k = 1; k <= cycles; ++k) store.commit_cycle(make_cycle("bench", numbered("c", k), 1000, k));
  }
  TempDir dir;
  Store store;
};

void BM_LoadProjectState(benchmark::State& state) {
  ReadFixture fixture(5);
  for (auto _ : state) benchmark::DoNotOptimize(fixture.store.load_project_state("bench"));
}
BENCHMARK(BM_LoadProjectState)->Unit(benchmark::kMillisecond);

void BM_FindCycle(benchmark::State& state) {
  ReadFixture fixture(50);
  for (auto _ : state) benchmark::DoNotOptimize(fixture.store.find_cycle("bench", "c25"));
}
BENCHMARK(BM_FindCycle)->Unit(benchmark::kMicrosecond);

void BM_RecentTests(benchmark::State& state) {
  ReadFixture fixture(50);
  for (auto _ : state) benchmark::DoNotOptimize(fixture.store.recent_tests("bench", 20));
}
BENCHMARK(BM_RecentTests)->Unit(benchmark::kMicrosecond);

void BM_ProjectSummary(benchmark::State& state) {
  ReadFixture fixture(50);
  for (auto _ : state) benchmark::DoNotOptimize(fixture.store.project_summary("bench"));
}
BENCHMARK(BM_ProjectSummary)->Unit(benchmark::kMicrosecond);

void BM_SaveServedOrder(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  TempDir dir;
  Store store(dir.file("bench.db"));
  std::vector<std::string> order;
  for (std::size_t i = 0; i < n; ++i) order.push_back(qprio::testing::test_name(i));
  std::uint64_t k = 0;
  for (auto _ : state) store.save_served_order("bench", numbered("c", ++k), order, 1);
  state.SetLabel("synchronous=FULL");
}
BENCHMARK(BM_SaveServedOrder)->Arg(1000)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

// One retention step (--retain-cycles): the results of one cycle of n tests deleted in one
// transaction, as the pruner does after each commit in steady state (synchronous=FULL).
void BM_PruneStep(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  TempDir dir;
  Store store(dir.file("bench.db"));
  auto cycle = make_cycle("bench", "c0", n, 1);
  store.commit_cycle(cycle);
  std::uint64_t k = 0;
  std::uint64_t through = 0;
  for (auto _ : state) {
    state.PauseTiming();
    cycle.cycle_id = numbered("c", ++k);
    store.commit_cycle(cycle);
    state.ResumeTiming();
    const auto step = store.prune_results("bench", 1, through, 5000, 500);
    through = step.through_seq;
    benchmark::DoNotOptimize(step);
  }
  state.counters["rows_per_s"] = benchmark::Counter(static_cast<double>(n * state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PruneStep)->Arg(1000)->Arg(5000)->Unit(benchmark::kMillisecond)->UseRealTime();

// qpriod backup of a database holding `cycles` cycles of 1,000 tests: online backup, fsync, check.
void BM_Backup(benchmark::State& state) {
  const auto cycles = static_cast<std::uint64_t>(state.range(0));
  TempDir dir;
  {
    Store store(dir.file("bench.db"), with_sync(Synchronous::normal));
    auto cycle = make_cycle("bench", "c0", 1000, 1);
    for (std::uint64_t c = 1; c <= cycles; ++c) {
      cycle.cycle_id = numbered("c", c);
      store.commit_cycle(cycle);
    }
  }
  std::uint64_t bytes = 0;
  for (auto _ : state) {
    const auto check = qprio::store::backup_database(dir.file("bench.db"), dir.file("backup.db"));
    bytes = check.bytes;
  }
  state.counters["MB"] = static_cast<double>(bytes) / 1e6;
}
BENCHMARK(BM_Backup)->Arg(200)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

BENCHMARK_MAIN();
