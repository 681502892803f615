#include "core/tcp/change_set.h"

#include <algorithm>
#include <iterator>

#include "core/tcp/test_file.h"
#include "core/util/fnv1a.h"

namespace qprio::tcp {

namespace {
template <class T>
void sort_unique(std::vector<T>& v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
}
std::string_view without_dot_slash(std::string_view file) noexcept {
  while (file.size() > 2 && file.substr(0, 2) == "./") file.remove_prefix(2);
  return file;
}
std::uint64_t hash_of(std::string_view s) noexcept {
  return util::fnv1a64(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()));
}
bool sorted_contains(const std::vector<std::string>& v, std::string_view x) noexcept {
  return std::binary_search(v.begin(), v.end(), x, [](std::string_view a, std::string_view b) { return a < b; });
}
}  // namespace

ChangeSet::ChangeSet(std::vector<std::string> files) : files_(std::move(files)) {
  for (std::string& f : files_)
    while (f.size() > 2 && f.compare(0, 2, "./") == 0) f.erase(0, 2);
  sort_unique(files_);
  stems_.reserve(files_.size());
  for (const std::string& f : files_) {
    std::string stem = file_stem(f);
    if (!stem.empty()) stems_.push_back(std::move(stem));
  }
  sort_unique(stems_);
  file_hashes_.reserve(files_.size());
  for (const std::string& f : files_) file_hashes_.push_back(path_hash(f));
  sort_unique(file_hashes_);
  stem_hashes_.reserve(stems_.size());
  for (const std::string& stem : stems_) stem_hashes_.push_back(stem_hash(stem));
  sort_unique(stem_hashes_);
  if (files_.size() > kMaxEvidenceFiles) return;
  // The files under one directory sit next to each other in sorted order, so a directory is new exactly
  // when the file before does not start with it: each is made once (a change of 100 files in a few
  // directories makes a few dozen, not 500 to sort and deduplicate), and in sorted order, since a later
  // file's new directory sorts after every directory of the files before it. One merge then gives the keys.
  std::vector<std::string> directories;
  std::string_view previous;
  for (const std::string& f : files_) {
    for (std::size_t slash = f.find('/'); slash != std::string::npos; slash = f.find('/', slash + 1)) {
      const std::string_view directory(f.data(), slash + 1);
      if (!previous.starts_with(directory)) directories.emplace_back(directory);
    }
    previous = f;
  }
  keys_.reserve(files_.size() + directories.size());
  std::merge(files_.begin(), files_.end(), std::make_move_iterator(directories.begin()),
             std::make_move_iterator(directories.end()), std::back_inserter(keys_));
  keys_.erase(std::unique(keys_.begin(), keys_.end()), keys_.end());  // a "file" ending in '/' is a directory too
  for (const std::string& f : files_) name_token_hashes(f, token_hashes_);
  sort_unique(token_hashes_);
}

bool ChangeSet::has_token_hash(std::uint64_t hash) const noexcept {
  return std::binary_search(token_hashes_.begin(), token_hashes_.end(), hash);
}

bool ChangeSet::contains(std::string_view file) const noexcept { return sorted_contains(files_, without_dot_slash(file)); }
bool ChangeSet::has_stem(std::string_view stem) const noexcept { return sorted_contains(stems_, stem); }
bool ChangeSet::contains_hash(std::uint64_t path) const noexcept {
  return std::binary_search(file_hashes_.begin(), file_hashes_.end(), path);
}
bool ChangeSet::has_stem_hash(std::uint64_t stem) const noexcept {
  return std::binary_search(stem_hashes_.begin(), stem_hashes_.end(), stem);
}
std::uint64_t ChangeSet::path_hash(std::string_view path) noexcept { return hash_of(without_dot_slash(path)); }
std::uint64_t ChangeSet::stem_hash(std::string_view stem) noexcept { return hash_of(stem); }

double ChangeSet::evidence_weight() const noexcept {
  constexpr double kTypicalChange = 8.0;
  return files_.size() <= kTypicalChange ? 1.0 : kTypicalChange / static_cast<double>(files_.size());
}

}  // namespace qprio::tcp
