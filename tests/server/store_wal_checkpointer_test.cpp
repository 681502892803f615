// WalCheckpointer: a commit that takes the WAL past the signal threshold is copied into the database file
// by the checkpoint thread, not by the commit; a WAL past the writer threshold is checkpointed by the
// committing writer itself; a checkpoint that fails makes check() throw; the store's ping() reports it.
#include <gtest/gtest.h>

#include <sqlite3.h>

#include <chrono>
#include <functional>
#include <vector>
#include <filesystem>
#include <string>
#include <thread>

#include "server/store/sqlite/connection.h"
#include "server/store/sqlite/sqlite_store.h"
#include "server/store/store_error.h"
#include "server/store/sqlite/wal_checkpointer.h"
#include "tests/support/temp_dir.h"

namespace qprio::store {
namespace {

std::uintmax_t bytes_on_disk(const std::filesystem::path& path) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  return ec ? 0 : size;
}

// A writer in WAL mode with a table of blobs, SQLite's own checkpoint off (the hook replaces it).
Connection open_writer(const std::filesystem::path& path) {
  Connection writer(path, ConnectionOptions{});
  writer.exec("CREATE TABLE IF NOT EXISTS blobs (id INTEGER PRIMARY KEY, bytes BLOB NOT NULL)");
  return writer;
}

// Commits `megabytes` MiB of blobs in one transaction (about 256 WAL pages per MiB).
void commit_blobs(Connection& writer, int megabytes) {
  writer.exec("BEGIN");
  for (int i = 0; i < megabytes; ++i) writer.exec("INSERT INTO blobs (bytes) VALUES (zeroblob(1048576))");
  writer.exec("COMMIT");
}

// A writer on a fresh database (wal.db) with a checkpointer installed on it.
struct CheckpointedWriter {
  explicit CheckpointedWriter(ConnectionOptions checkpoint_options = {}, CheckpointThresholds thresholds = {})
      : path(dir.file("wal.db")), writer(open_writer(path)), checkpointer(path, checkpoint_options, thresholds) {
    checkpointer.install(writer);
  }
  qprio::testing::TempDir dir;
  std::filesystem::path path;
  Connection writer;
  WalCheckpointer checkpointer;  // destroyed first: it uninstalls its hook from the writer
};

bool eventually(const std::function<bool()>& condition) {
  // A bound so that a broken checkpointer fails the test instead of hanging it; not a timing assertion.
  for (int i = 0; i < 3000; ++i) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return condition();
}

TEST(WalCheckpointer, APastThresholdWalIsCopiedIntoTheDatabaseByTheThread) {
  CheckpointedWriter db;
  const auto before = bytes_on_disk(db.path);
  commit_blobs(db.writer, 8);  // ~2,000 pages: past the signal threshold of 1,000
  EXPECT_TRUE(eventually([&] { return db.checkpointer.completed() >= 1; }));
  EXPECT_GE(bytes_on_disk(db.path), before + (std::uintmax_t{8} << 20));
  EXPECT_NO_THROW(db.checkpointer.check());
}

TEST(WalCheckpointer, ASmallCommitDoesNotWakeTheThread) {
  CheckpointedWriter db;
  db.writer.exec("INSERT INTO blobs (bytes) VALUES (zeroblob(100))");
  EXPECT_EQ(db.checkpointer.completed(), 0u);
}

TEST(WalCheckpointer, AWalPastTheWriterThresholdIsCheckpointedByTheCommit) {
  // The thread is never woken: whatever is checkpointed, the committing writer did.
  CheckpointedWriter db(ConnectionOptions{}, CheckpointThresholds{1 << 30, 500});
  const auto before = bytes_on_disk(db.path);
  commit_blobs(db.writer, 4);  // ~1,000 pages: past 500
  EXPECT_EQ(db.checkpointer.completed(), 1u);  // synchronously, in the commit
  EXPECT_GE(bytes_on_disk(db.path), before + (std::uintmax_t{4} << 20));
}

TEST(WalCheckpointer, BackToBackCommitsKeepTheWalBounded) {
  // Small thresholds: the thread is woken after 100 pages, the writer steps in at 400. Commits of 128
  // pages back to back leave the thread no pause to finish in; the WAL must still restart.
  CheckpointedWriter db(ConnectionOptions{}, CheckpointThresholds{100, 400});
  for (int c = 0; c < 60; ++c) {
    db.writer.exec("BEGIN");
    db.writer.exec("INSERT INTO blobs (bytes) VALUES (zeroblob(524288))");
    db.writer.exec("COMMIT");
  }
  const std::filesystem::path wal(db.path.string() + "-wal");
  // At most the writer's bound plus one commit of ~132 frames (4,096 bytes and a 24-byte header each,
  // after the 32-byte WAL header), far below the 60 x 0.5 MiB written.
  EXPECT_LE(bytes_on_disk(wal), std::uintmax_t{(400 + 140) * 4120 + 32}) << bytes_on_disk(wal);
  EXPECT_GE(db.checkpointer.completed(), 1u);
}

TEST(WalCheckpointer, AFailedCheckpointIsReportedByCheck) {
  // A read-only connection cannot write the database file: its checkpoints fail.
  ConnectionOptions read_only;
  read_only.read_only = true;
  CheckpointedWriter db(read_only);
  commit_blobs(db.writer, 8);
  EXPECT_TRUE(eventually([&] {
    try {
      db.checkpointer.check();
      return false;
    } catch (const StoreError&) {
      return true;
    }
  }));
  try {
    db.checkpointer.check();
    ADD_FAILURE() << "check() did not throw";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("WAL checkpoint"), std::string::npos) << e.what();
  }
  EXPECT_EQ(db.checkpointer.completed(), 0u);
}

TEST(WalCheckpointer, TheStoresWalIsCheckpointedAndPingStaysHealthy) {
  qprio::testing::TempDir dir;
  const auto path = dir.file("store.db");
  SqliteStore store(path);
  {
    // Through the store's own writer (whose hook is the store's checkpointer): orders of 10,000 names.
    std::vector<std::string> order;
    for (int k = 0; k < 10000; ++k) order.push_back(std::string("pkg.SomeReasonablyLongTestName").append(std::to_string(k)));
    for (int c = 0; c < 40; ++c) store.save_served_order("p", std::string("cycle-").append(std::to_string(c)), order, 0, {});
  }
  // 40 orders of ~380 KB, ~95 new pages each: the WAL passed 1,000 pages at least three times, and each
  // time the thread was woken and copied what it held (about ten orders, 3.8 MB) into the database file,
  // which starts at a few pages.
  EXPECT_TRUE(eventually([&] { return bytes_on_disk(path) > (std::uintmax_t{2} << 20); }));
  EXPECT_NO_THROW(store.ping());
}

}  // namespace
}  // namespace qprio::store
