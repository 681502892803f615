#include "core/tcp/change_set.h"

#include <algorithm>

#include "core/tcp/test_file.h"

namespace qprio::tcp {

namespace {
void sort_unique(std::vector<std::string>& v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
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
  if (files_.size() > kMaxEvidenceFiles) return;
  for (const std::string& f : files_) {
    keys_.push_back(f);
    for (std::size_t slash = f.find('/'); slash != std::string::npos; slash = f.find('/', slash + 1))
      keys_.push_back(f.substr(0, slash + 1));
    for (std::string& t : name_tokens(f)) tokens_.push_back(std::move(t));
  }
  sort_unique(keys_);
  sort_unique(tokens_);
  for (const std::string& f : files_) name_token_hashes(f, token_hashes_);
  std::sort(token_hashes_.begin(), token_hashes_.end());
  token_hashes_.erase(std::unique(token_hashes_.begin(), token_hashes_.end()), token_hashes_.end());
}

bool ChangeSet::has_token_hash(std::uint64_t hash) const noexcept {
  return std::binary_search(token_hashes_.begin(), token_hashes_.end(), hash);
}

bool ChangeSet::contains(std::string_view file) const noexcept {
  while (file.size() > 2 && file.substr(0, 2) == "./") file.remove_prefix(2);
  return sorted_contains(files_, file);
}
bool ChangeSet::has_stem(std::string_view stem) const noexcept { return sorted_contains(stems_, stem); }
bool ChangeSet::has_token(std::string_view token) const noexcept { return sorted_contains(tokens_, token); }

double ChangeSet::evidence_weight() const noexcept {
  constexpr double kTypicalChange = 8.0;
  return files_.size() <= kTypicalChange ? 1.0 : kTypicalChange / static_cast<double>(files_.size());
}

}  // namespace qprio::tcp
