// Readers never wait for a write (SQLite: WAL + reader connections); concurrent writers and readers on
// several projects only ever see whole cycles, and racing commits of one cycle id write it once (both
// backends).
#include <gtest/gtest.h>

#include <atomic>
#include <string>
#include <thread>
#include <vector>

#include "server/store/sqlite/connection.h"
#include "server/store/sqlite/sqlite_store.h"
#include "server/store/store.h"
#include "server/store/sqlite/transaction.h"
#include "tests/support/store_fixture.h"

namespace qprio::store {
namespace {

using qprio::testing::make_cycle;
using qprio::testing::StoreContract;
using qprio::testing::stored_cycle;
using qprio::testing::TempDir;

// A zero busy timeout turns any wait for a lock into an immediate StoreError(busy), so "does not
// wait" is checked without measuring time.
std::string project_name(int p) { return qprio::testing::numbered("project-", static_cast<std::uint64_t>(p)); }

StoreOptions no_waiting() {
  StoreOptions options;
  options.busy_timeout = std::chrono::milliseconds(0);
  return options;
}

TEST(StoreConcurrency, ReadsDoNotWaitForAnOpenWriteTransaction) {
  TempDir dir;
  SqliteStore store(dir.file("q.db"), no_waiting());
  store.commit_cycle(make_cycle("alpha", "c1", 50, 1));
  store.save_served_order("alpha", "c2", std::vector<std::string>{"x"}, 1, {});

  // Another connection holds the write lock with uncommitted changes.
  Connection other(dir.file("q.db"), {});
  Transaction writing(other, TransactionMode::immediate);
  other.exec("INSERT INTO projects (name, created_at) VALUES ('ghost', 0)");
  other.exec("UPDATE models SET version = 99");

  EXPECT_NO_THROW(store.ping());
  const auto projects = store.list_projects();
  ASSERT_EQ(projects.size(), 1u);  // the uncommitted project is invisible
  EXPECT_EQ(projects[0].model_version, 1u);
  EXPECT_FALSE(store.project_exists("ghost"));
  const auto state = store.load_project_state("alpha");
  ASSERT_TRUE(state && state->model);
  EXPECT_EQ(state->model->version, 1u);
  EXPECT_EQ(state->histories.size(), 50u);
  EXPECT_TRUE(stored_cycle(store, "alpha", "c1").has_value());
  EXPECT_TRUE(store.find_served_order("alpha", "c2").has_value());
  EXPECT_EQ(store.recent_tests("alpha", 10).size(), 50u);
  EXPECT_TRUE(store.project_summary("alpha").has_value());
  EXPECT_EQ(store.evaluations("alpha", 10)->size(), 1u);
}

TEST(StoreConcurrency, WriteWhileAnotherProcessHoldsTheLockIsBusy) {
  TempDir dir;
  SqliteStore store(dir.file("q.db"), no_waiting());
  Connection other(dir.file("q.db"), {});
  {
    Transaction writing(other, TransactionMode::immediate);
    try {
      store.commit_cycle(make_cycle("alpha", "c1", 5, 1));
      FAIL() << "committed while another connection held the write lock";
    } catch (const StoreError& e) {
      EXPECT_EQ(e.kind(), StoreErrorKind::busy) << e.what();
    }
  }
  // The lock is gone with the other transaction: the same commit now succeeds.
  EXPECT_TRUE(store.commit_cycle(make_cycle("alpha", "c1", 5, 1)).committed);
}

class StoreConcurrent : public qprio::testing::StoreContract {};
INSTANTIATE_STORE_CONTRACT(StoreConcurrent);

TEST_P(StoreConcurrent, ConcurrentWritersAndReadersSeeOnlyWholeCycles) {
  StoreOptions options;
  options.readers = 3;
  const auto opened = open(options);
  Store& store = *opened;
  constexpr int kProjects = 4;
  constexpr int kCycles = 15;
  std::atomic<int> writers_left{kProjects};
  std::atomic<int> torn_reads{0};
  std::atomic<int> reads{0};

  std::vector<std::thread> threads;
  for (int p = 0; p < kProjects; ++p) {
    threads.emplace_back([&, p] {
      const std::string project = project_name(p);
      for (int k = 1; k <= kCycles; ++k) {
        auto cycle = make_cycle(project, qprio::testing::numbered("c", k), static_cast<std::size_t>(20 + p), static_cast<std::uint64_t>(k));
        cycle.base_model_version = static_cast<std::uint64_t>(k - 1);
        store.commit_cycle(cycle);
      }
      --writers_left;
    });
  }
  for (int r = 0; r < 4; ++r) {
    threads.emplace_back([&, r] {
      // Every commit writes cycle k together with model version k: a snapshot where they differ,
      // or where a cycle lacks its evaluation, would be a torn read.
      while (writers_left.load() > 0) {
        for (const auto& counts : store.list_projects()) {
          if (counts.cycles != counts.model_version) ++torn_reads;
        }
        const std::string project = project_name(r % kProjects);
        if (const auto summary = store.project_summary(project)) {
          if (summary->counts.cycles != summary->evaluation.cycles) ++torn_reads;
          if (summary->counts.cycles != summary->counts.model_version) ++torn_reads;
        }
        if (const auto state = store.load_project_state(project); state && state->model) {
          if (state->model->version != state->last_seq) ++torn_reads;
          for (const auto& h : state->histories) {
            if (h.runs != state->model->version) ++torn_reads;  // make_cycle sets runs = version
          }
        }
        ++reads;
      }
    });
  }
  for (auto& t : threads) t.join();

  EXPECT_EQ(torn_reads.load(), 0);
  EXPECT_GT(reads.load(), 0);
  const auto projects = store.list_projects();
  ASSERT_EQ(projects.size(), static_cast<std::size_t>(kProjects));
  for (int p = 0; p < kProjects; ++p) {
    EXPECT_EQ(projects[p].cycles, static_cast<std::uint64_t>(kCycles));
    EXPECT_EQ(projects[p].tests, static_cast<std::uint64_t>(20 + p));
    EXPECT_EQ(projects[p].model_version, static_cast<std::uint64_t>(kCycles));
  }
}

TEST_P(StoreConcurrent, RacingCommitsOfOneCycleIdWriteItOnce) {
  const auto opened = open();
  Store& store = *opened;
  std::atomic<int> committed{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&] {
      if (store.commit_cycle(make_cycle("alpha", "same", 30, 1)).committed) ++committed;
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(committed.load(), 1);
  EXPECT_EQ(store.list_projects().at(0).cycles, 1u);
}

}  // namespace
}  // namespace qprio::store
