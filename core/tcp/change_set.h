// ChangeSet: the files one cycle's change touched (repository-relative paths, deduplicated and sorted),
// with what the change signals look up in them: every directory prefix, the normalised stems and the
// name tokens (as hashes). Built once per request (a POST's evaluation and learning share one); immutable
// afterwards, so thread-safe to read.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace qprio::tcp {

class ChangeSet {
 public:
  // At most this many files are read as evidence of one change: beyond it (a merge, a vendored update) a
  // change says little about any one test, and learning from it would flatten every project's evidence.
  static constexpr std::size_t kMaxEvidenceFiles = 1000;

  ChangeSet() = default;
  // `files` in any order, duplicates merged. A leading "./" is dropped, so "./a.c" and "a.c" are one file.
  explicit ChangeSet(std::vector<std::string> files);

  bool empty() const noexcept { return files_.empty(); }
  std::size_t size() const noexcept { return files_.size(); }
  std::span<const std::string> files() const noexcept { return files_; }
  bool contains(std::string_view file) const noexcept;
  // Whether a changed file's normalised stem (test_file.h, file_stem) equals `stem`.
  bool has_stem(std::string_view stem) const noexcept;
  // The same two questions by hash (path_hash, stem_hash), for what NameFacts worked out once per test.
  bool contains_hash(std::uint64_t path) const noexcept;
  bool has_stem_hash(std::uint64_t stem) const noexcept;
  // The hash contains_hash compares: of `path` with its leading "./" dropped, as contains() reads it.
  static std::uint64_t path_hash(std::string_view path) noexcept;
  static std::uint64_t stem_hash(std::string_view stem) noexcept;
  // The keys co-failure evidence is counted under: each changed file and each of its directories
  // ("a/b/c.x" gives "a/b/c.x", "a/b/", "a/"), deduplicated, sorted. Empty for a change of more than
  // kMaxEvidenceFiles files.
  std::span<const std::string> keys() const noexcept { return keys_; }
  // Whether a lowercased word of the changed paths (test_file.h, name_tokens) has this hash, as
  // name_token_hashes gives it; never for a change of more than kMaxEvidenceFiles files.
  bool has_token_hash(std::uint64_t hash) const noexcept;
  bool has_tokens() const noexcept { return !token_hashes_.empty(); }
  // How much one file of this change weighs as evidence: 1 for a change of up to 8 files, falling as
  // 8 / files beyond, so a change of 500 files moves a co-failure count as much as one of 8.
  double evidence_weight() const noexcept;

 private:
  std::vector<std::string> files_;
  std::vector<std::string> stems_;
  std::vector<std::uint64_t> file_hashes_;  // path_hash of each file, sorted, distinct
  std::vector<std::uint64_t> stem_hashes_;  // stem_hash of each stem, sorted, distinct
  std::vector<std::string> keys_;
  std::vector<std::uint64_t> token_hashes_;  // sorted, distinct
};

}  // namespace qprio::tcp
