// ReaderPool: a fixed set of read-only connections lent out one per reading thread at a time.
// Thread-safe: acquire() may be called from any thread; a Lease is used by one thread.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <mutex>
#include <vector>

#include "server/store/sqlite/connection.h"

namespace qprio::store {

class ReaderPool {
 public:
  ReaderPool(const std::filesystem::path& path, std::size_t size, const ConnectionOptions& options);
  ReaderPool(const ReaderPool&) = delete;
  ReaderPool& operator=(const ReaderPool&) = delete;

  class Lease {
   public:
    Lease(ReaderPool& pool, std::unique_ptr<Connection> connection) noexcept
        : pool_(&pool), connection_(std::move(connection)) {}
    ~Lease();
    Lease(Lease&&) noexcept = default;
    Lease& operator=(Lease&&) = delete;
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;

    Connection& operator*() const noexcept { return *connection_; }
    Connection* operator->() const noexcept { return connection_.get(); }

   private:
    ReaderPool* pool_;
    std::unique_ptr<Connection> connection_;
  };

  // Waits while every connection is lent out.
  Lease acquire();
  std::size_t size() const noexcept { return size_; }

 private:
  void give_back(std::unique_ptr<Connection> connection) noexcept;

  std::size_t size_;
  std::mutex mutex_;
  std::condition_variable available_;
  std::vector<std::unique_ptr<Connection>> idle_;
};

}  // namespace qprio::store
