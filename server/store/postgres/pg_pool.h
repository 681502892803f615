// PgPool: at most N libpq connections to one database, opened on first need and lent out one per
// calling thread at a time; a connection that was lost (server restart, network) is discarded when it
// comes back, and so is every idle one opened before the loss, so the next call reconnects instead of
// failing on a dead socket. This is what lets a replica recover by itself when PostgreSQL returns.
// Thread-safe: acquire() may be called from any thread; a Lease is used by one thread.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "server/store/postgres/pg_connection.h"

namespace qprio::store::pg {

class PgPool {
 public:
  // `wait` bounds how long acquire() waits for a connection another thread holds.
  PgPool(std::string conninfo, std::size_t size, std::chrono::milliseconds wait);
  PgPool(const PgPool&) = delete;
  PgPool& operator=(const PgPool&) = delete;

  class Lease {
   public:
    Lease(PgPool& pool, std::unique_ptr<PgConnection> connection, std::uint64_t epoch) noexcept
        : pool_(&pool), connection_(std::move(connection)), epoch_(epoch) {}
    ~Lease();
    Lease(Lease&& other) noexcept = default;
    Lease& operator=(Lease&&) = delete;
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;

    PgConnection& operator*() const noexcept { return *connection_; }
    PgConnection* operator->() const noexcept { return connection_.get(); }

   private:
    PgPool* pool_;
    std::unique_ptr<PgConnection> connection_;
    std::uint64_t epoch_;
  };

  // An idle connection, or a new one while fewer than `size` exist. Throws StoreError: unavailable
  // when the server cannot be reached, busy when every connection stays lent out for `wait`.
  Lease acquire();

 private:
  void give_back(std::unique_ptr<PgConnection> connection, std::uint64_t epoch) noexcept;

  const std::string conninfo_;
  const std::size_t size_;
  const std::chrono::milliseconds wait_;
  std::mutex mutex_;
  std::condition_variable available_;
  std::vector<std::unique_ptr<PgConnection>> idle_;
  std::size_t open_ = 0;    // idle plus lent out plus being opened
  std::uint64_t epoch_ = 0; // bumped when a lent connection comes back lost: older idle ones are stale
};

}  // namespace qprio::store::pg
