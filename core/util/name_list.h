// NameList: a sequence of names held in one buffer (the bytes of every name back to back and one end
// offset per name), for the request and answer lists of 100,000 names where one std::string each costs an
// allocation and a free per name. Reads hand out std::string_view, valid until the next push_back.
// Not thread-safe for writers; const methods may run concurrently.
#pragma once

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <iterator>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace qprio::util {

class NameList {
 public:
  class const_iterator {
   public:
    using iterator_category = std::random_access_iterator_tag;
    using value_type = std::string_view;
    using difference_type = std::ptrdiff_t;
    using pointer = void;
    using reference = std::string_view;

    const_iterator() = default;
    const_iterator(const NameList* list, std::size_t index) : list_(list), index_(index) {}
    std::string_view operator*() const { return (*list_)[index_]; }
    std::string_view operator[](difference_type n) const { return (*list_)[index_ + n]; }
    const_iterator& operator++() { ++index_; return *this; }
    const_iterator operator++(int) { const_iterator old = *this; ++index_; return old; }
    const_iterator& operator--() { --index_; return *this; }
    const_iterator operator--(int) { const_iterator old = *this; --index_; return old; }
    const_iterator& operator+=(difference_type n) { index_ += n; return *this; }
    const_iterator& operator-=(difference_type n) { index_ -= n; return *this; }
    friend const_iterator operator+(const_iterator it, difference_type n) { return it += n; }
    friend const_iterator operator+(difference_type n, const_iterator it) { return it += n; }
    friend const_iterator operator-(const_iterator it, difference_type n) { return it -= n; }
    friend difference_type operator-(const const_iterator& a, const const_iterator& b) {
      return static_cast<difference_type>(a.index_) - static_cast<difference_type>(b.index_);
    }
    friend bool operator==(const const_iterator& a, const const_iterator& b) { return a.index_ == b.index_; }
    friend auto operator<=>(const const_iterator& a, const const_iterator& b) { return a.index_ <=> b.index_; }

   private:
    const NameList* list_ = nullptr;
    std::size_t index_ = 0;
  };
  using iterator = const_iterator;
  using value_type = std::string_view;
  using size_type = std::size_t;

  NameList() = default;
  NameList(std::initializer_list<std::string_view> names) {
    for (std::string_view name : names) push_back(name);
  }
  template <class Names>
  static NameList of(const Names& names) {
    NameList list;
    std::size_t bytes = 0;
    for (const auto& name : names) bytes += std::string_view(name).size();
    list.reserve(std::size(names), bytes);
    for (const auto& name : names) list.push_back(name);
    return list;
  }

  void reserve(std::size_t names, std::size_t bytes) {
    ends_.reserve(names);
    bytes_.reserve(bytes);
  }
  // Throws std::length_error beyond 4 GiB of name bytes (the offsets are 32-bit).
  void push_back(std::string_view name) {
    if (name.size() > kMaxBytes - bytes_.size()) throw std::length_error("NameList: more than 4 GiB of names");
    bytes_.append(name);
    ends_.push_back(static_cast<std::uint32_t>(bytes_.size()));
  }
  void pop_back() noexcept {
    ends_.pop_back();
    bytes_.resize(ends_.empty() ? 0 : ends_.back());
  }
  void clear() noexcept {
    bytes_.clear();
    ends_.clear();
  }

  std::string_view operator[](std::size_t i) const noexcept {
    const std::uint32_t begin = i == 0 ? 0 : ends_[i - 1];
    return std::string_view(bytes_.data() + begin, ends_[i] - begin);
  }
  std::string_view back() const noexcept { return (*this)[ends_.size() - 1]; }
  std::size_t size() const noexcept { return ends_.size(); }
  bool empty() const noexcept { return ends_.empty(); }
  // The bytes of all names together.
  std::size_t name_bytes() const noexcept { return bytes_.size(); }
  const_iterator begin() const noexcept { return const_iterator(this, 0); }
  const_iterator end() const noexcept { return const_iterator(this, ends_.size()); }

  std::vector<std::string_view> views() const {
    std::vector<std::string_view> out;
    out.reserve(size());
    for (std::size_t i = 0; i < size(); ++i) out.push_back((*this)[i]);
    return out;
  }
  std::vector<std::string> strings() const { return std::vector<std::string>(begin(), end()); }

  friend bool operator==(const NameList& a, const NameList& b) noexcept {
    return a.ends_ == b.ends_ && a.bytes_ == b.bytes_;
  }
  friend bool operator==(const NameList& a, const std::vector<std::string>& b) noexcept {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i)
      if (a[i] != b[i]) return false;
    return true;
  }

 private:
  static constexpr std::size_t kMaxBytes = 0xffffffffu;
  std::string bytes_;
  std::vector<std::uint32_t> ends_;  // end offset in bytes_ of each name
};

}  // namespace qprio::util
