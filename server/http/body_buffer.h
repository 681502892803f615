// BodyBuffer: the bytes of one request body as they are read. A body that declares a large
// Content-Length lives in an anonymous mapping of its own, unmapped whole when the request ends: from the
// worker thread's heap it would stay in that worker's arena (server/runtime/heap_policy.h keeps freed memory for
// reuse), one 9 MB body per worker that ever read one. Smaller or undeclared bodies use the heap. Either
// way kPadding zero bytes follow the body, so the JSON reader reads it in place instead of copying it.
// Not thread-safe: one request's reader, then its handler, own it in turn.
#pragma once

#include <cstddef>
#include <memory>
#include <string_view>
#include <vector>

namespace qprio::server {

class BodyBuffer {
 public:
  // Bodies declared at least this large are read into a mapping.
  static constexpr std::size_t kMappedFromBytes = 1u << 20;
  // Zero bytes readable after view()'s end (simdjson reads up to 64 bytes past the end of its input).
  static constexpr std::size_t kPadding = 64;

  BodyBuffer() = default;
  // Space for `declared` bytes, from the declared Content-Length (already checked against the limit).
  void reserve(std::size_t declared);
  void append(const char* data, std::size_t n);
  std::size_t size() const noexcept { return mapping_ ? mapped_size_ : size_; }
  // The body; kPadding zero bytes follow it.
  std::string_view view() const noexcept;
  // Whether the bytes are in a mapping (for tests).
  bool mapped() const noexcept { return static_cast<bool>(mapping_); }

 private:
  struct Unmap {
    std::size_t bytes;
    void operator()(char* base) const noexcept;
  };
  void grow_heap(std::size_t bytes);  // the heap buffer holds `bytes` and the padding after them

  std::unique_ptr<char, Unmap> mapping_{nullptr, Unmap{0}};
  std::size_t mapped_size_ = 0;
  std::vector<char> heap_;  // when there is no mapping: the body's size_ bytes, then zeros
  std::size_t size_ = 0;
};

}  // namespace qprio::server
