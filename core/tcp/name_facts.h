// NameFacts: what the change signals read of a test's name alone, worked out once when the name is
// interned rather than at every ranking and every POST: the length and hash of the file part of a
// path-like id (file_of_id, a prefix of the name), the hash of its stem (test_stem without a file), and
// the hashes of its name tokens (name_token_hashes), sorted and distinct. Dense by the prioritizer's test
// id, append-only, in flat arrays; a prioritizer shares it with its copies as it shares its names (a
// writer that interns new names clones both). Hash equality stands for string equality here, as it does
// for the name tokens (64-bit FNV-1a of a few thousand names).
// Not thread-safe for writers; const methods may run concurrently.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace qprio::tcp {

class NameFacts {
 public:
  struct Of {
    std::uint32_t id_file_length = 0;  // 0: the id names no file
    std::uint64_t id_file_hash = 0;    // of the id's file part with leading "./" dropped (ChangeSet::contains)
    bool has_stem = false;
    std::uint64_t stem_hash = 0;  // of test_stem(name, "")
    std::span<const std::uint64_t> tokens;
  };

  // The facts of `name`, which gets the next id (size()).
  void append(std::string_view name);
  // The same facts worked out of `name` without a table, its tokens left empty: what own_file_changed
  // reads of a test the table does not hold.
  static Of of_name(std::string_view name);
  std::size_t size() const noexcept { return stems_.size(); }
  Of of(std::uint32_t id) const noexcept {
    const std::uint32_t begin = id == 0 ? 0 : token_ends_[id - 1];
    return Of{id_files_[id].length, id_files_[id].hash, has_stem_[id] != 0, stems_[id],
              std::span<const std::uint64_t>(tokens_).subspan(begin, token_ends_[id] - begin)};
  }
  void reserve(std::size_t names);
  // Heap bytes held (capacities).
  std::size_t memory_bytes() const noexcept;

 private:
  struct IdFile {
    std::uint64_t hash = 0;
    std::uint32_t length = 0;
  };
  std::vector<IdFile> id_files_;
  std::vector<std::uint64_t> stems_;
  std::vector<std::uint8_t> has_stem_;
  std::vector<std::uint32_t> token_ends_;
  std::vector<std::uint64_t> tokens_;
};

}  // namespace qprio::tcp
