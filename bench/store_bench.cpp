// Storage benchmarks: committing a cycle in one transaction with reused prepared statements versus
// the naive row-by-row path (one transaction and one prepare per row, bench/row_by_row_writer.h), a
// rerun of a revision (the flaky-by-revision rule in the commit), the daemon's reads (the flaky view
// among them), one retention step and a backup.
// Run: build/bin/store_bench [--db postgresql://...] [--benchmark_filter=...]. Without --db every
// benchmark uses a SQLite file in a temporary directory under TMPDIR; with a PostgreSQL URI the commit,
// read, served-order and retention benchmarks run on that database (projects named per run) and the
// SQLite-only ones (row by row, backup) are skipped. bench/postgres_cluster.sh starts a local server.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <vector>
#include <string>

#include "bench/row_by_row_writer.h"
#include "server/store/sqlite/backup.h"
#include "server/store/sqlite/connection.h"
#include "server/store/sqlite/sqlite_store.h"
#include "server/store/store.h"
#include "tests/support/store_fixture.h"

namespace {

using qprio::store::SqliteStore;
using qprio::store::Store;
using qprio::store::StoreOptions;
using qprio::store::Synchronous;
using qprio::testing::make_cycle;
using qprio::testing::numbered;
using qprio::testing::TempDir;

// --db: empty for SQLite files in temporary directories.
std::string& db_flag() {
  static std::string db;
  return db;
}
bool on_postgres() { return qprio::store::is_postgres_uri(db_flag()); }

// A project name unique to this run and call, so benchmarks on one PostgreSQL database never meet.
std::string fresh_project() {
  static const std::string run = std::to_string(std::chrono::system_clock::now().time_since_epoch().count());
  static int k = 0;
  return "bench-" + run + "-" + std::to_string(++k);
}

StoreOptions with_sync(Synchronous sync) {
  StoreOptions options;
  options.synchronous = sync;
  return options;
}

Synchronous sync_arg(std::int64_t arg) { return arg == 0 ? Synchronous::normal : Synchronous::full; }
const char* sync_label(std::int64_t arg) {
  if (on_postgres()) return "PostgreSQL, the server's synchronous_commit";
  return arg == 0 ? "synchronous=NORMAL" : "synchronous=FULL";
}

// The store a benchmark runs on: a SQLite file in `dir`, or the --db PostgreSQL database.
std::unique_ptr<Store> bench_store(const TempDir& dir, StoreOptions options = {}) {
  if (on_postgres()) return qprio::store::open_store(db_flag(), options);
  return std::make_unique<SqliteStore>(dir.file("bench.db"), options);
}

// Steady state: the same tests every cycle, so tests and features are upserts of existing rows.
void BM_CommitCycle(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  if (on_postgres() && state.range(1) == 0) {
    state.SkipWithError("synchronous=NORMAL is SQLite's; PostgreSQL keeps the server's setting");
    return;
  }
  TempDir dir;
  const auto opened = bench_store(dir, with_sync(sync_arg(state.range(1))));
  Store& store = *opened;
  // Built before timing: only the store's work is measured. The id changes each iteration.
  auto cycle = make_cycle(fresh_project(), "warm", n, 1);
  store.commit_cycle(cycle);
  std::uint64_t k = 0;
  for (auto _ : state) {
    cycle.client_id = numbered("c", ++k);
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
  if (on_postgres()) {
    state.SkipWithError("SQLite only");
    return;
  }
  const auto n = static_cast<std::size_t>(state.range(0));
  TempDir dir;
  { SqliteStore migrate_only(dir.file("bench.db")); }
  qprio::store::ConnectionOptions options;
  options.synchronous = sync_arg(state.range(1));
  qprio::store::Connection connection(dir.file("bench.db"), options);
  auto cycle = make_cycle("bench", "warm", n, 1);
  qprio::store::write_cycle_row_by_row(connection, cycle);
  std::uint64_t k = 0;
  for (auto _ : state) {
    cycle.client_id = numbered("c", ++k);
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
  explicit ReadFixture(std::size_t cycles) : opened(bench_store(dir, with_sync(Synchronous::normal))), store(*opened) {
    for (std::size_t k = 1; k <= cycles; ++k) store.commit_cycle(make_cycle(project, numbered("c", k), 1000, k));
  }
  TempDir dir;
  std::string project = fresh_project();
  std::unique_ptr<Store> opened;
  Store& store;
};

void BM_LoadProjectState(benchmark::State& state) {
  ReadFixture fixture(5);
  for (auto _ : state) benchmark::DoNotOptimize(fixture.store.load_project_state(fixture.project));
}
BENCHMARK(BM_LoadProjectState)->Unit(benchmark::kMillisecond);

void BM_CycleResults(benchmark::State& state) {
  ReadFixture fixture(50);
  for (auto _ : state) benchmark::DoNotOptimize(fixture.store.cycle_results(fixture.project, "c25"));
}
BENCHMARK(BM_CycleResults)->Unit(benchmark::kMicrosecond);

void BM_RecentTests(benchmark::State& state) {
  ReadFixture fixture(50);
  for (auto _ : state) benchmark::DoNotOptimize(fixture.store.recent_tests(fixture.project, 20));
}
BENCHMARK(BM_RecentTests)->Unit(benchmark::kMicrosecond);

void BM_ProjectSummary(benchmark::State& state) {
  ReadFixture fixture(50);
  for (auto _ : state) benchmark::DoNotOptimize(fixture.store.project_summary(fixture.project));
}
BENCHMARK(BM_ProjectSummary)->Unit(benchmark::kMicrosecond);

void BM_SaveServedOrder(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  TempDir dir;
  const auto opened = bench_store(dir);
  const std::string project = fresh_project();
  std::vector<std::string> order;
  for (std::size_t i = 0; i < n; ++i) order.push_back(qprio::testing::test_name(i));
  std::uint64_t k = 0;
  for (auto _ : state) opened->save_served_order(project, numbered("c", ++k), order, 1, {});
  state.SetLabel(sync_label(1));
}
BENCHMARK(BM_SaveServedOrder)->Arg(1000)->Unit(benchmark::kMillisecond)->UseRealTime();

// A cycle of `n` tests of revision `revision`. `churn` false: the same one test in a hundred fails in every
// cycle, and one in a thousand more, which moves with `k` (a rerun disagrees on a few tests); true: every
// third test from k on fails, so each cycle of one revision disagrees with the one before it on two tests
// in three (the most the rule has to write).
qprio::store::NewCycle rerun(const std::string& project, std::uint64_t k, std::size_t n, const std::string& revision,
                             bool churn) {
  auto cycle = make_cycle(project, numbered("c", k), n, k, 0);
  cycle.revision = revision;
  cycle.failures = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const bool failed = churn ? (i + k) % 3 == 0 : i % 100 == 0 || i % 1000 == k % 1000;
    cycle.results[i].verdict = failed ? qprio::tcp::Verdict::failed : qprio::tcp::Verdict::passed;
    cycle.histories[i].last_verdict = cycle.results[i].verdict;
    if (failed) ++cycle.failures;
  }
  return cycle;
}

// A commit of a rerun of a revision with `earlier` committed cycles of it (at most the 20 compared): the
// revision-disagreement rule runs inside the commit over the earlier cycles' results.
void BM_CommitRevisionRerun(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const auto earlier = static_cast<std::uint64_t>(state.range(1));
  const bool churn = state.range(2) != 0;
  TempDir dir;
  const auto opened = bench_store(dir);
  Store& store = *opened;
  const std::string project = fresh_project();
  std::uint64_t k = 0;
  for (; k < earlier; ++k) store.commit_cycle(rerun(project, k + 1, n, "steady", churn));
  for (auto _ : state) {
    state.PauseTiming();
    ++k;
    auto cycle = rerun(project, k, n, earlier > 0 ? "steady" : numbered("r", k), churn);
    state.ResumeTiming();
    benchmark::DoNotOptimize(store.commit_cycle(cycle));
  }
  state.SetLabel(std::string(sync_label(1)) + (churn ? ", two in three disagree" : ", a few disagree"));
}
BENCHMARK(BM_CommitRevisionRerun)
    ->ArgsProduct({{1000, 10000}, {0, 1, 20}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// GET .../flaky over the newest 100 of 200 cycles of 1,000 tests, each revision run twice (every result
// of the second run disagreeing or not as rerun() makes them) and every seventh test marked flaky.
void BM_FlakyTests(benchmark::State& state) {
  TempDir dir;
  const auto opened = bench_store(dir, with_sync(Synchronous::normal));
  Store& store = *opened;
  const std::string project = fresh_project();
  for (std::uint64_t k = 1; k <= 200; ++k) store.commit_cycle(rerun(project, k, 1000, numbered("r", (k + 1) / 2), true));
  for (auto _ : state) benchmark::DoNotOptimize(store.flaky_tests(project, 100));
}
BENCHMARK(BM_FlakyTests)->Unit(benchmark::kMillisecond);

}  // namespace

// One retention step (--retain-cycles): the results of one cycle of n tests deleted in one
// transaction, as the pruner does after each commit in steady state (synchronous=FULL).
void BM_PruneStep(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  TempDir dir;
  const auto opened = bench_store(dir);
  Store& store = *opened;
  const std::string project = fresh_project();
  auto cycle = make_cycle(project, "c0", n, 1);
  store.commit_cycle(cycle);
  std::uint64_t k = 0;
  std::uint64_t through = 0;
  for (auto _ : state) {
    state.PauseTiming();
    cycle.client_id = numbered("c", ++k);
    store.commit_cycle(cycle);
    state.ResumeTiming();
    const auto step = store.prune_results(project, 1, through, 5000, 500);
    through = step.through_seq;
    benchmark::DoNotOptimize(step);
  }
  state.counters["rows_per_s"] = benchmark::Counter(static_cast<double>(n * state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PruneStep)->Arg(1000)->Arg(5000)->Unit(benchmark::kMillisecond)->UseRealTime();

// qpriod backup of a database holding `cycles` cycles of 1,000 tests: online backup, fsync, check.
void BM_Backup(benchmark::State& state) {
  if (on_postgres()) {
    state.SkipWithError("SQLite only (PostgreSQL: pg_dump)");
    return;
  }
  const auto cycles = static_cast<std::uint64_t>(state.range(0));
  TempDir dir;
  {
    SqliteStore store(dir.file("bench.db"), with_sync(Synchronous::normal));
    auto cycle = make_cycle("bench", "c0", 1000, 1);
    for (std::uint64_t c = 1; c <= cycles; ++c) {
      cycle.client_id = numbered("c", c);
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

// The steady commits of --probe, kept out of line so that callgrind can count only them:
//   valgrind --tool=callgrind --toggle-collect='*probe_steady_commits*' build/bin/store_bench --probe 100000
// Each cycle's history blobs are 200 bytes, about what tcp::TestHistory::to_bytes writes.
[[gnu::noinline]] std::vector<double> probe_steady_commits(Store& store, qprio::store::NewCycle& cycle, int commits) {
  std::vector<double> ms;
  for (int k = 1; k <= commits; ++k) {
    cycle.client_id = numbered("steady", static_cast<std::uint64_t>(k));
    cycle.model.version += 1;
    const auto start = std::chrono::steady_clock::now();
    store.commit_cycle(cycle);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  }
  return ms;
}

int run_probe(std::size_t n, int commits) {
  TempDir dir;
  const auto opened = bench_store(dir);
  auto cycle = make_cycle(fresh_project(), "warm", n, 1);
  for (auto& h : cycle.histories) h.history.resize(200, 0x5a);
  const auto start = std::chrono::steady_clock::now();
  opened->commit_cycle(cycle);
  const double warm = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  const auto ms = probe_steady_commits(*opened, cycle, commits);
  std::printf("%s, %zu tests: first commit %.1f ms; steady commits", on_postgres() ? "postgres" : "sqlite", n, warm);
  for (const double m : ms) std::printf(" %.1f", m);
  std::printf(" ms\n");
  return 0;
}

// --db URI (or --db=URI) and --probe N [--probe-commits K] are ours; everything else goes to Google
// Benchmark. --probe commits one cycle of N tests, then K (default 3) more of the same tests, and
// prints their wall times.
int main(int argc, char** argv) {
  std::vector<char*> rest;
  std::size_t probe = 0;
  int probe_commits = 3;
  for (int i = 0; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--db" && i + 1 < argc) {
      db_flag() = argv[++i];
    } else if (arg.rfind("--db=", 0) == 0) {
      db_flag() = arg.substr(5);
    } else if (arg == "--probe" && i + 1 < argc) {
      probe = std::stoul(argv[++i]);
    } else if (arg == "--probe-commits" && i + 1 < argc) {
      probe_commits = std::stoi(argv[++i]);
    } else {
      rest.push_back(argv[i]);
    }
  }
  if (probe > 0) return run_probe(probe, probe_commits);
  int rest_count = static_cast<int>(rest.size());
  benchmark::Initialize(&rest_count, rest.data());
  if (benchmark::ReportUnrecognizedArguments(rest_count, rest.data())) return 1;
  benchmark::AddCustomContext("db", on_postgres() ? qprio::store::redacted_db(db_flag()) : "SQLite, temporary files");
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
