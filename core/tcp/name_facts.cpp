#include "core/tcp/name_facts.h"

#include <algorithm>
#include <string>

#include "core/tcp/change_set.h"
#include "core/tcp/test_file.h"

namespace qprio::tcp {

void NameFacts::append(std::string_view name) {
  const std::string_view id_file = file_of_id(name);
  id_files_.push_back(IdFile{id_file.empty() ? 0 : ChangeSet::path_hash(id_file), static_cast<std::uint32_t>(id_file.size())});
  const std::string stem = test_stem(name, {});
  has_stem_.push_back(stem.empty() ? 0 : 1);
  stems_.push_back(stem.empty() ? 0 : ChangeSet::stem_hash(stem));
  const std::size_t from = tokens_.size();
  name_token_hashes(name, tokens_);
  std::sort(tokens_.begin() + static_cast<std::ptrdiff_t>(from), tokens_.end());
  tokens_.erase(std::unique(tokens_.begin() + static_cast<std::ptrdiff_t>(from), tokens_.end()), tokens_.end());
  token_ends_.push_back(static_cast<std::uint32_t>(tokens_.size()));
}

void NameFacts::reserve(std::size_t names) {
  id_files_.reserve(names);
  stems_.reserve(names);
  has_stem_.reserve(names);
  token_ends_.reserve(names);
  tokens_.reserve(names * 4);
}

std::size_t NameFacts::memory_bytes() const noexcept {
  return id_files_.capacity() * sizeof(IdFile) + stems_.capacity() * sizeof(std::uint64_t) + has_stem_.capacity() +
         token_ends_.capacity() * sizeof(std::uint32_t) + tokens_.capacity() * sizeof(std::uint64_t);
}

}  // namespace qprio::tcp
