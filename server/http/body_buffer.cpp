#include "server/http/body_buffer.h"

#include <sys/mman.h>

#include <cstring>

namespace qprio::server {

void BodyBuffer::Unmap::operator()(char* base) const noexcept { munmap(base, bytes); }

void BodyBuffer::reserve(std::size_t declared) {
  if (declared < kMappedFromBytes || mapping_ || size_ > 0) {
    if (!mapping_) heap_.reserve(declared + kPadding);
    return;
  }
  // A fresh mapping reads as zeros: the padding after the body needs no writing.
  const std::size_t bytes = declared + kPadding;
  void* base = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (base == MAP_FAILED) {
    heap_.reserve(bytes);  // no mapping to be had: the heap then, as for any other body
    return;
  }
  mapping_ = std::unique_ptr<char, Unmap>(static_cast<char*>(base), Unmap{bytes});
}

void BodyBuffer::grow_heap(std::size_t bytes) {
  // resize zero-fills what it adds, and only the body's bytes are ever written: the rest stays zero.
  if (heap_.size() < bytes + kPadding) heap_.resize(bytes + kPadding);
}

void BodyBuffer::append(const char* data, std::size_t n) {
  if (mapping_ && mapped_size_ + n + kPadding > mapping_.get_deleter().bytes) {
    // More than was declared (httplib stops at Content-Length, so only a misuse gets here): move to the heap.
    grow_heap(mapped_size_ + n);
    std::memcpy(heap_.data(), mapping_.get(), mapped_size_);
    size_ = mapped_size_;
    mapping_.reset();
    mapped_size_ = 0;
  }
  if (mapping_) {
    std::memcpy(mapping_.get() + mapped_size_, data, n);
    mapped_size_ += n;
  } else {
    grow_heap(size_ + n);
    std::memcpy(heap_.data() + size_, data, n);
    size_ += n;
  }
}

std::string_view BodyBuffer::view() const noexcept {
  static constexpr char kNothing[kPadding] = {};
  if (mapping_) return {mapping_.get(), mapped_size_};
  if (heap_.empty()) return {kNothing, 0};
  return {heap_.data(), size_};
}

}  // namespace qprio::server
