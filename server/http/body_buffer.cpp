#include "server/http/body_buffer.h"

#include <sys/mman.h>

#include <cstring>

namespace qprio::server {

void BodyBuffer::Unmap::operator()(char* base) const noexcept { munmap(base, bytes); }

void BodyBuffer::reserve(std::size_t declared) {
  if (declared < kMappedFromBytes || mapping_ || !text_.empty()) {
    if (!mapping_) text_.reserve(declared);
    return;
  }
  void* base = mmap(nullptr, declared, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (base == MAP_FAILED) {
    text_.reserve(declared);  // no mapping to be had: the heap then, as for any other body
    return;
  }
  mapping_ = std::unique_ptr<char, Unmap>(static_cast<char*>(base), Unmap{declared});
}

void BodyBuffer::append(const char* data, std::size_t n) {
  if (mapping_ && mapped_size_ + n > mapping_.get_deleter().bytes) {
    // More than was declared (httplib stops at Content-Length, so only a misuse gets here): move to the heap.
    text_.reserve(mapped_size_ + n);
    text_.assign(mapping_.get(), mapped_size_);
    mapping_.reset();
    mapped_size_ = 0;
  }
  if (mapping_) {
    std::memcpy(mapping_.get() + mapped_size_, data, n);
    mapped_size_ += n;
  } else {
    text_.append(data, n);
  }
}

std::string_view BodyBuffer::view() const noexcept {
  if (mapping_) return {mapping_.get(), mapped_size_};
  return text_;
}

}  // namespace qprio::server
