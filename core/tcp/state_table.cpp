#include "core/tcp/state_table.h"

namespace qprio::tcp {

const StateStats StateTable::kUnwritten{};

std::size_t StateTable::memory_bytes() const noexcept {
  std::size_t bytes = pages_.capacity() * sizeof(std::shared_ptr<Page>);
  for (const auto& page : pages_)
    if (page) bytes += sizeof(Page) + 2 * sizeof(long);  // the page and make_shared's control block counts
  return bytes;
}

bool operator==(const StateTable& x, const StateTable& y) noexcept {
  if (x.states_ != y.states_) return false;
  for (std::size_t s = 0; s < x.states_; ++s)
    if (!(x.at(s) == y.at(s))) return false;
  return true;
}

}  // namespace qprio::tcp
