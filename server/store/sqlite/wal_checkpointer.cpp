#include "server/store/sqlite/wal_checkpointer.h"

#include <sqlite3.h>

#include <chrono>

#include "server/store/sqlite/sqlite_error.h"

namespace qprio::store {

WalCheckpointer::WalCheckpointer(const std::filesystem::path& path, const ConnectionOptions& options,
                                 CheckpointThresholds thresholds)
    : connection_(path, options), thresholds_(thresholds), thread_([this] { serve(); }) {}

WalCheckpointer::~WalCheckpointer() {
  if (writer_ != nullptr) sqlite3_wal_hook(writer_, nullptr, nullptr);
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  changed_.notify_all();
  thread_.join();
}

void WalCheckpointer::install(Connection& writer) {
  writer_ = writer.handle();
  sqlite3_wal_hook(writer_, &WalCheckpointer::on_commit, this);
}

void WalCheckpointer::check() const {
  std::lock_guard lock(mutex_);
  if (failure_) throw *failure_;
}

std::uint64_t WalCheckpointer::completed() const {
  std::lock_guard lock(mutex_);
  return completed_;
}

int WalCheckpointer::on_commit(void* self, sqlite3* db, const char*, int pages) noexcept {
  auto& checkpointer = *static_cast<WalCheckpointer*>(self);
  if (pages >= checkpointer.thresholds_.writer_pages) {
    // The thread has fallen behind. SQLite does not wait for another checkpointer, so take the turn from
    // the thread (waiting for it to finish the checkpoint it is in: seconds at most, it copies at most
    // this bound) and copy the rest here: with no reader on old frames the WAL is then wholly copied and
    // the next commit starts it over. PASSIVE, not RESTART: a long reader (a backup, an export) must not
    // stall the commit; it only delays the restart until it ends.
    {
      std::unique_lock lock(checkpointer.mutex_);
      checkpointer.changed_.wait_for(lock, std::chrono::seconds(5), [&] { return !checkpointer.running_; });
      checkpointer.running_ = true;
      checkpointer.pending_ = false;  // this checkpoint is the one the thread would have run
    }
    checkpointer.checkpoint(db);
    checkpointer.finish_turn();
  } else if (pages >= checkpointer.thresholds_.signal_pages) {
    {
      std::lock_guard lock(checkpointer.mutex_);
      checkpointer.pending_ = true;
    }
    checkpointer.changed_.notify_all();
  }
  // The commit has happened whatever the checkpoint did: an error here would make SQLite report the
  // committed statement as failed.
  return SQLITE_OK;
}

void WalCheckpointer::finish_turn() {
  {
    std::lock_guard lock(mutex_);
    running_ = false;
  }
  changed_.notify_all();
}

void WalCheckpointer::serve() {
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      changed_.wait(lock, [this] { return stopping_ || (pending_ && !running_); });
      if (stopping_) return;  // the last connection to close checkpoints the WAL anyway
      pending_ = false;
      running_ = true;
    }
    checkpoint(connection_.handle());
    finish_turn();
  }
}

void WalCheckpointer::checkpoint(sqlite3* db) {
  int wal_pages = 0;
  int copied_pages = 0;
  const int rc = sqlite3_wal_checkpoint_v2(db, "main", SQLITE_CHECKPOINT_PASSIVE, &wal_pages, &copied_pages);
  std::optional<StoreError> failure;
  if (rc != SQLITE_OK && (rc & 0xff) != SQLITE_BUSY) {  // busy: another checkpoint is running; the next one catches up
    try {
      throw_sqlite_error(db, rc, "WAL checkpoint of '" + connection_.path().string() + "'");
    } catch (const StoreError& e) {
      failure = e;
    }
  }
  std::lock_guard lock(mutex_);
  if (rc == SQLITE_OK) ++completed_;
  if (failure || rc == SQLITE_OK) failure_ = std::move(failure);
}

}  // namespace qprio::store
