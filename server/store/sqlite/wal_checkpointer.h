// WalCheckpointer: copies the SQLite write-ahead log back into the database file on a thread of its own,
// so that commits do not. SQLite's default runs that checkpoint inside the COMMIT that takes the WAL past
// 1,000 pages: a 100,000-test cycle writes about 26 MB of WAL, and its commit then also copied them into
// the database file and synced it (45 of the commit's 94 ms). Here the writer's WAL hook only signals;
// this thread runs PASSIVE checkpoints on its own connection, which wait for no reader and no writer.
// Back-to-back commits can keep a PASSIVE checkpoint from ever finishing before the next commit begins,
// and the WAL only starts over from its beginning after one has: so a commit that finds the WAL past
// `writer_pages` waits for the thread to finish, then checkpoints the rest itself, which bounds the WAL
// to about writer_pages plus one commit while no reader holds old frames (a long reader delays the
// restart until it ends, as it does SQLite's own checkpoint). A checkpoint that fails (other than for
// being busy) is kept as the store's health: check() throws it until a later checkpoint succeeds.
// Thread-safe: install() once, from the thread that owns the writer, before its first commit; check(),
// completed() from any thread. The destructor uninstalls the hook, stops the thread and joins it.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <thread>

#include "server/store/sqlite/connection.h"
#include "server/store/store_error.h"

struct sqlite3;

namespace qprio::store {

struct CheckpointThresholds {
  int signal_pages = 1000;     // WAL pages after a commit that wake the checkpoint thread (SQLite's default)
  int writer_pages = 16384;    // WAL pages at which the committing writer checkpoints itself (64 MiB at 4 KiB)
};

class WalCheckpointer {
 public:
  // Opens the checkpoint connection to the (existing, WAL-mode) database at `path`. Throws StoreError.
  WalCheckpointer(const std::filesystem::path& path, const ConnectionOptions& options,
                  CheckpointThresholds thresholds = {});
  ~WalCheckpointer();
  WalCheckpointer(const WalCheckpointer&) = delete;
  WalCheckpointer& operator=(const WalCheckpointer&) = delete;

  // Replaces SQLite's automatic checkpoint of `writer` with the signal to this thread.
  void install(Connection& writer);
  // Throws the failure of the latest checkpoint, if it failed.
  void check() const;
  // Checkpoints run to their end so far (by the thread or by the writer).
  std::uint64_t completed() const;

 private:
  static int on_commit(void* self, sqlite3* db, const char* schema, int pages) noexcept;
  void serve();
  // A PASSIVE checkpoint on `db` (the thread's connection or the writer); records the outcome, never throws.
  void checkpoint(sqlite3* db);
  void finish_turn();  // running_ = false, and tell the waiters

  Connection connection_;
  CheckpointThresholds thresholds_;
  sqlite3* writer_ = nullptr;  // where the hook is installed
  mutable std::mutex mutex_;
  // Notified whenever one of the three flags below changes. running_: a checkpoint is under way, by the
  // thread or by the writer (they take turns: SQLite refuses a second checkpointer instead of waiting).
  std::condition_variable changed_;
  bool pending_ = false;  // a commit passed signal_pages since the thread's last turn
  bool running_ = false;
  bool stopping_ = false;
  std::uint64_t completed_ = 0;
  std::optional<StoreError> failure_;
  std::thread thread_;  // last: starts once everything above exists
};

}  // namespace qprio::store
