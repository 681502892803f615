// kill -9 durability: a child process commits cycles in a loop and reports each acknowledged
// commit through a pipe; after SIGKILL every acknowledged cycle must be present and complete, and
// no cycle may be partial.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <string>
#include <vector>

#include "server/store/sqlite/connection.h"
#include "server/store/sqlite/sqlite_store.h"
#include "tests/support/store_fixture.h"

namespace qprio::store {
namespace {

using qprio::testing::make_cycle;
using qprio::testing::stored_cycle;
using qprio::testing::TempDir;

constexpr std::size_t kTests = 150;

// Runs in the forked child: never returns. Continues after whatever the database already holds.
[[noreturn]] void commit_forever(const std::filesystem::path& db, int ack_fd) {
  try {
    SqliteStore store(db);
    std::uint64_t next = 1;
    if (const auto state = store.load_project_state("crash")) next = state->last_seq + 1;
    for (;; ++next) {
      auto cycle = make_cycle("crash", qprio::testing::numbered("c", next), kTests, next);
      cycle.base_model_version = next - 1;
      store.commit_cycle(cycle);
      const std::uint64_t ack = next;
      if (::write(ack_fd, &ack, sizeof ack) != static_cast<ssize_t>(sizeof ack)) ::_exit(3);
    }
  } catch (...) {
    ::_exit(2);
  }
}

std::int64_t scalar(Connection& c, const std::string& sql) {
  auto s = c.prepare(sql);
  EXPECT_TRUE(s.step()) << sql;
  return s.column_int(0);
}

// Kills the child after `acks_before_kill` acknowledgements; returns the highest acknowledged cycle.
std::uint64_t run_and_kill(const std::filesystem::path& db, int acks_before_kill) {
  int fds[2];
  EXPECT_EQ(::pipe(fds), 0);
  const pid_t child = ::fork();
  if (child == 0) {
    ::close(fds[0]);
    commit_forever(db, fds[1]);
  }
  ::close(fds[1]);
  std::uint64_t highest = 0;
  int seen = 0;
  std::uint64_t ack = 0;
  while (seen < acks_before_kill && ::read(fds[0], &ack, sizeof ack) == static_cast<ssize_t>(sizeof ack)) {
    highest = ack;
    ++seen;
  }
  ::kill(child, SIGKILL);
  // Acknowledgements written before the kill are still in the pipe.
  while (::read(fds[0], &ack, sizeof ack) == static_cast<ssize_t>(sizeof ack)) highest = ack;
  ::close(fds[0]);
  int status = 0;
  ::waitpid(child, &status, 0);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "child ended on its own, status " << status;
  EXPECT_EQ(seen, acks_before_kill) << "child stopped acknowledging early";
  return highest;
}

void expect_whole_cycles(const std::filesystem::path& db, std::uint64_t acknowledged) {
  SqliteStore store(db);  // recovery of the WAL happens here
  const auto state = store.load_project_state("crash");
  ASSERT_TRUE(state && state->model);
  // Everything acknowledged is there; at most one more commit finished between ack and kill.
  EXPECT_GE(state->last_seq, acknowledged);
  EXPECT_LE(state->last_seq, acknowledged + 1);
  EXPECT_EQ(state->model->version, state->last_seq);
  EXPECT_EQ(state->model->model_blob, make_cycle("crash", "x", 0, state->last_seq).model.model_blob);
  for (std::uint64_t k = 1; k <= acknowledged; ++k) {
    const auto cycle = stored_cycle(store, "crash", qprio::testing::numbered("c", k));
    ASSERT_TRUE(cycle.has_value()) << "acknowledged cycle " << k << " is missing";
    EXPECT_TRUE(cycle->evaluation.has_value()) << k;
  }
  ASSERT_EQ(state->histories.size(), kTests);
  for (const auto& h : state->histories) EXPECT_EQ(h.runs, state->last_seq) << h.test;

  ConnectionOptions options;
  options.read_only = true;
  Connection c(db, options);
  EXPECT_EQ(scalar(c, "SELECT count(*) FROM cycles"), static_cast<std::int64_t>(state->last_seq));
  EXPECT_EQ(scalar(c, "SELECT count(*) FROM cycles c WHERE (SELECT count(*) FROM results r WHERE r.cycle_id = c.id) != c.tests"), 0)
      << "a cycle is missing results";
  EXPECT_EQ(scalar(c, "SELECT count(*) FROM cycles c WHERE NOT EXISTS (SELECT 1 FROM evaluations e WHERE e.cycle_id = c.id)"), 0);
  auto integrity = c.prepare("PRAGMA integrity_check");
  ASSERT_TRUE(integrity.step());
  EXPECT_EQ(integrity.column_text(0), "ok");
}

TEST(StoreCrash, KillNineLosesNoAcknowledgedCycleAndLeavesNoPartialOne) {
  TempDir dir;
  const auto db = dir.file("crash.db");
  // Several rounds on the same file: each restart recovers and continues from what was committed.
  for (int acks : {5, 12, 20}) {
    const auto acknowledged = run_and_kill(db, acks);
    ASSERT_GT(acknowledged, 0u);
    expect_whole_cycles(db, acknowledged);
    if (HasFatalFailure()) return;
  }
}

}  // namespace
}  // namespace qprio::store
