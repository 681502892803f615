#include "core/rl/paged_q_table.h"

#include <algorithm>

namespace qprio::rl {

const StateValues PagedQTable::kUnwritten{};

StateValues& PagedQTable::write(std::size_t s) {
  ++writes_;
  std::shared_ptr<Page>& page = pages_[s / kPageStates];
  if (!page)
    page = std::make_shared<Page>();
  else if (page.use_count() > 1)
    page = std::make_shared<Page>(*page);
  page->written |= std::uint64_t{1} << (s % kPageStates);
  return page->values[s % kPageStates];
}

std::size_t PagedQTable::memory_bytes() const noexcept {
  std::size_t bytes = pages_.capacity() * sizeof(std::shared_ptr<Page>);
  for (const auto& page : pages_)
    if (page) bytes += sizeof(Page) + 2 * sizeof(long);  // the page and make_shared's control block counts
  return bytes;
}

bool operator==(const PagedQTable& x, const PagedQTable& y) noexcept {
  if (x.states_ != y.states_) return false;
  for (std::size_t s = 0; s < x.states_; ++s)
    if (!(x.at(s) == y.at(s))) return false;
  return true;
}

EvidenceBatch::Scratch& EvidenceBatch::scratch() noexcept {
  thread_local Scratch s;
  return s;
}

EvidenceBatch::EvidenceBatch(PagedQTable& table, std::size_t expected_states) : table_(table), scratch_(scratch()) {
  const std::size_t states = table.states();
  if (scratch_.gain.size() < states) {
    scratch_.gain.assign(states, 0.0);
    scratch_.reached.assign(states, 0);
  }
  for (std::uint32_t s : scratch_.states) {  // a batch that threw half-way (out of memory) left these written
    scratch_.gain[s] = 0.0;
    scratch_.reached[s] = 0;
  }
  scratch_.states.clear();
  scratch_.states.reserve(std::min(states, expected_states));  // no growth while learning
}

void EvidenceBatch::learn(std::uint32_t state, double reward0, double reward1) {
  table_.learn(state, reward0, reward1);
  scratch_.gain[state] += reward1 - reward0;
  if (!scratch_.reached[state]) {
    scratch_.reached[state] = 1;
    scratch_.states.push_back(state);
  }
}

std::span<const std::uint32_t> EvidenceBatch::close() {
  for (std::uint32_t s : scratch_.states) {
    StateValues& v = table_.write(s);
    if (v.batches < PagedQTable::kMaxCount) ++v.batches;
    v.batch_gain_sq += scratch_.gain[s] * scratch_.gain[s];
    scratch_.gain[s] = 0.0;
    scratch_.reached[s] = 0;
  }
  return scratch_.states;
}

}  // namespace qprio::rl
