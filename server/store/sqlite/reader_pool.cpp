#include "server/store/sqlite/reader_pool.h"

namespace qprio::store {

ReaderPool::ReaderPool(const std::filesystem::path& path, std::size_t size, const ConnectionOptions& options)
    : size_(size == 0 ? 1 : size) {
  ConnectionOptions read_options = options;
  read_options.read_only = true;
  idle_.reserve(size_);
  for (std::size_t i = 0; i < size_; ++i) idle_.push_back(std::make_unique<Connection>(path, read_options));
}

ReaderPool::Lease::~Lease() {
  if (connection_) pool_->give_back(std::move(connection_));
}

ReaderPool::Lease ReaderPool::acquire() {
  std::unique_lock lock(mutex_);
  available_.wait(lock, [this] { return !idle_.empty(); });
  auto connection = std::move(idle_.back());
  idle_.pop_back();
  return Lease(*this, std::move(connection));
}

void ReaderPool::give_back(std::unique_ptr<Connection> connection) noexcept {
  {
    std::lock_guard lock(mutex_);
    idle_.push_back(std::move(connection));
  }
  available_.notify_one();
}

}  // namespace qprio::store
