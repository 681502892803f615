#include "core/tcp/name_facts.h"

#include <string>

#include "core/tcp/change_set.h"
#include "core/tcp/test_file.h"

namespace qprio::tcp {

NameFacts::Of NameFacts::of_name(std::string_view name) {
  Of of;
  const std::string_view id_file = file_of_id(name);
  of.id_file_length = static_cast<std::uint32_t>(id_file.size());
  of.id_file_hash = id_file.empty() ? 0 : ChangeSet::path_hash(id_file);
  const std::string stem = test_stem(name, {});
  of.has_stem = !stem.empty();
  of.stem_hash = stem.empty() ? 0 : ChangeSet::stem_hash(stem);
  return of;
}

void NameFacts::append(std::string_view name) {
  const Of of = of_name(name);
  id_files_.push_back(IdFile{of.id_file_hash, of.id_file_length});
  has_stem_.push_back(of.has_stem ? 1 : 0);
  stems_.push_back(of.stem_hash);
  distinct_token_hashes(name, {}, tokens_);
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
