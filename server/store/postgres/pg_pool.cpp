#include "server/store/postgres/pg_pool.h"

namespace qprio::store::pg {

PgPool::PgPool(std::string conninfo, std::size_t size, std::chrono::milliseconds wait)
    : conninfo_(std::move(conninfo)), size_(size == 0 ? 1 : size), wait_(wait) {}

PgPool::Lease::~Lease() {
  if (connection_) pool_->give_back(std::move(connection_), epoch_);
}

PgPool::Lease PgPool::acquire() {
  std::uint64_t epoch = 0;
  std::vector<std::unique_ptr<PgConnection>> stale;  // closed when acquire returns, outside the lock
  {
    std::unique_lock lock(mutex_);
    const bool got = available_.wait_for(lock, wait_, [&] { return !idle_.empty() || open_ < size_; });
    if (!got) {
      throw StoreError(StoreErrorKind::busy, "every PostgreSQL connection of the pool (" + std::to_string(size_) +
                                                 ") stayed in use for " + std::to_string(wait_.count()) + " ms");
    }
    epoch = epoch_;
    while (!idle_.empty()) {
      auto connection = std::move(idle_.back());
      idle_.pop_back();
      if (connection->looks_alive()) return Lease(*this, std::move(connection), epoch);
      // Closed by the server while idle (e.g. it restarted): reconnect instead of failing a call on it.
      --open_;
      stale.push_back(std::move(connection));
    }
    ++open_;  // reserved while connecting outside the lock
  }
  try {
    return Lease(*this, std::make_unique<PgConnection>(conninfo_), epoch);
  } catch (...) {
    std::lock_guard lock(mutex_);
    --open_;
    available_.notify_one();
    throw;
  }
}

void PgPool::give_back(std::unique_ptr<PgConnection> connection, std::uint64_t epoch) noexcept {
  const bool keep = connection->healthy() && connection->idle();
  std::unique_ptr<PgConnection> closing;  // closed outside the lock
  std::vector<std::unique_ptr<PgConnection>> stale;
  {
    std::lock_guard lock(mutex_);
    if (keep && epoch == epoch_) {
      idle_.push_back(std::move(connection));
    } else {
      closing = std::move(connection);
      --open_;
      if (!keep) {
        // One lost connection means the server (or the path to it) went away: the idle ones opened
        // before are most likely dead too, and a request should not be the one to find out.
        ++epoch_;
        open_ -= idle_.size();
        stale.swap(idle_);
      }
    }
  }
  available_.notify_all();
}

}  // namespace qprio::store::pg
