// ByteWriter / ByteReader: little-endian encoding of the plain values qprio persists (models, histories),
// and DecodeError, the typed failure of reading a blob that is truncated, corrupt or of another version.
// Plain values; each instance is used by one thread at a time.
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "core/util/fnv1a.h"

namespace qprio::tcp {

class DecodeError : public std::runtime_error {
 public:
  enum class Kind { truncated, bad_magic, wrong_version, corrupt };
  DecodeError(Kind kind, const std::string& what) : std::runtime_error(what), kind_(kind) {}
  Kind kind() const noexcept { return kind_; }

 private:
  Kind kind_;
};

class ByteWriter {
 public:
  // One allocation for a history's blob (about 170 bytes) instead of one per doubling of the buffer.
  static constexpr std::size_t kInitialCapacity = 256;
  ByteWriter() { bytes_.reserve(kInitialCapacity); }

  void u8(std::uint8_t v) { bytes_.push_back(v); }
  void u32(std::uint32_t v) { put(&v, sizeof v); }
  void u64(std::uint64_t v) { put(&v, sizeof v); }
  void f64(double v) { put(&v, sizeof v); }
  void str(std::string_view s) {
    u32(static_cast<std::uint32_t>(s.size()));
    put(s.data(), s.size());
  }
  void raw(std::span<const std::uint8_t> b) { bytes_.insert(bytes_.end(), b.begin(), b.end()); }
  // Several fixed-size values laid out one after another, as u32 / u64 / f64 would write them, in one
  // append: the per-record form of the large tables (a commit writes every reached state of a model).
  template <class... T>
  void record(const T&... values) {
    static_assert((std::is_trivially_copyable_v<T> && ...));
    const std::size_t at = bytes_.size();
    bytes_.resize(at + (sizeof(T) + ...));
    std::uint8_t* out = bytes_.data() + at;
    ((std::memcpy(out, &values, sizeof(T)), out += sizeof(T)), ...);
  }
  void reserve(std::size_t n) { bytes_.reserve(n); }
  std::size_t size() const noexcept { return bytes_.size(); }
  // Overwrites the 8 bytes at `at` (written before, e.g. a count or checksum known only later).
  void patch_u64(std::size_t at, std::uint64_t v) noexcept { std::memcpy(bytes_.data() + at, &v, sizeof v); }
  std::vector<std::uint8_t> take() && { return std::move(bytes_); }
  const std::vector<std::uint8_t>& bytes() const noexcept { return bytes_; }

 private:
  static_assert(std::endian::native == std::endian::little, "qprio blobs are little-endian");
  void put(const void* p, std::size_t n) {
    const std::size_t at = bytes_.size();
    bytes_.resize(at + n);
    std::memcpy(bytes_.data() + at, p, n);
  }
  std::vector<std::uint8_t> bytes_;
};

class ByteReader {
 public:
  ByteReader(std::span<const std::uint8_t> bytes, std::string_view what) : bytes_(bytes), what_(what) {}

  std::uint8_t u8() { return get<std::uint8_t>(); }
  std::uint32_t u32() { return get<std::uint32_t>(); }
  std::uint64_t u64() { return get<std::uint64_t>(); }
  double f64() { return get<double>(); }
  std::string str() {
    const std::uint32_t n = u32();
    need(n);
    std::string s(reinterpret_cast<const char*>(bytes_.data() + pos_), n);
    pos_ += n;
    return s;
  }
  std::size_t remaining() const noexcept { return bytes_.size() - pos_; }
  // A length read from the blob, checked against what is left so corrupt sizes never allocate wildly.
  std::size_t count(std::size_t element_bytes) {
    const std::uint64_t n = u64();
    if (element_bytes != 0 && n > remaining() / element_bytes) fail(DecodeError::Kind::truncated, "count exceeds data");
    return static_cast<std::size_t>(n);
  }
  void expect_end() {
    if (pos_ != bytes_.size()) fail(DecodeError::Kind::corrupt, "trailing bytes");
  }
  [[noreturn]] void fail(DecodeError::Kind kind, std::string_view why) const {
    throw DecodeError(kind, std::string(what_) + ": " + std::string(why));
  }

 private:
  template <class T>
  T get() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  void need(std::size_t n) const {
    if (n > bytes_.size() - pos_) fail(DecodeError::Kind::truncated, "truncated");
  }
  std::span<const std::uint8_t> bytes_;
  std::string_view what_;
  std::size_t pos_ = 0;
};

// Blobs carry an FNV-1a checksum of their body, so a flipped byte is a typed error rather than a
// silently wrong model.
using util::fnv1a64;

}  // namespace qprio::tcp
