// StateTable: the pairwise agent's learned values per pair state (the summed reward of each action and the
// evidence counted in failing cycles), stored in fixed-size pages that are allocated on first write and
// shared copy-on-write between copies.
// Why pages: a project's failing cycles reach a few hundred of the tens of thousands of pair states, so a
// dense table would cost about 1 MB per project for zeros; and the daemon learns each cycle on a copy of
// the model, which then copies only the pages the cycle writes.
// Thread-safety: const methods may run concurrently on one table and on tables sharing pages; a non-const
// method needs exclusive access to its own table only (a shared page is cloned before it is written).
#pragma once

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace qprio::tcp {

// One pair state (a, b): Q of "a first" and of "b first" (summed rewards), the distinct failing cycles
// that reached it and the sum over those cycles of the squared per-cycle gain.
struct StateStats {
  double a_first = 0.0;
  double b_first = 0.0;
  double cycle_sq = 0.0;
  std::uint32_t cycles = 0;
  friend bool operator==(const StateStats&, const StateStats&) = default;
};

class StateTable {
 public:
  static constexpr std::size_t kPageStates = 64;

  StateTable() = default;
  explicit StateTable(std::size_t states) : states_(states), pages_((states + kPageStates - 1) / kPageStates) {}

  std::size_t states() const noexcept { return states_; }
  // The stats of state s (all zero when never written). s < states().
  const StateStats& at(std::size_t s) const noexcept {
    const Page* page = pages_[s / kPageStates].get();
    return page ? page->stats[s % kPageStates] : kUnwritten;
  }
  // Writable stats of state s: allocates its page, or clones it when another table shares it.
  StateStats& write(std::size_t s) {
    ++writes_;
    std::shared_ptr<Page>& page = pages_[s / kPageStates];
    if (!page) page = std::make_shared<Page>();
    else if (page.use_count() > 1) page = std::make_shared<Page>(*page);
    page->written |= std::uint64_t{1} << (s % kPageStates);
    return page->stats[s % kPageStates];
  }

  // Calls to write() since construction (copies carry the count on): what tells a cache derived from the
  // table whether the table changed since (AgentModel::decisions).
  std::uint64_t writes() const noexcept { return writes_; }

  // Heap bytes of the pages this table references (shared pages counted in full) and its directory.
  std::size_t memory_bytes() const noexcept;
  // Calls f(state, stats) for every state with cycles > 0, in ascending state order. Reads only the
  // states ever written (a page's mask), not whole pages: a table with change buckets holds a few
  // thousand reached states on a megabyte or two of pages, and a commit serializes it every cycle.
  template <class F>
  void for_each_reached(F&& f) const {
    for (std::size_t p = 0; p < pages_.size(); ++p) {
      if (!pages_[p]) continue;
      for (std::uint64_t left = pages_[p]->written; left != 0; left &= left - 1) {
        const std::size_t k = static_cast<std::size_t>(std::countr_zero(left));
        const std::size_t s = p * kPageStates + k;
        if (s < states_ && pages_[p]->stats[k].cycles > 0) f(s, pages_[p]->stats[k]);
      }
    }
  }

  // Calls f(state, stats) for every state on an allocated page (written or not), in ascending state
  // order: every state whose stats may differ from zero.
  template <class F>
  void for_each_stored(F&& f) const {
    for (std::size_t p = 0; p < pages_.size(); ++p) {
      if (!pages_[p]) continue;
      for (std::size_t k = 0; k < kPageStates && p * kPageStates + k < states_; ++k) f(p * kPageStates + k, pages_[p]->stats[k]);
    }
  }

  // Equal when every state's stats are equal (an unwritten page equals a page of zeros).
  friend bool operator==(const StateTable& x, const StateTable& y) noexcept;

 private:
  struct Page {
    std::array<StateStats, kPageStates> stats{};
    std::uint64_t written = 0;  // bit k: stats[k] was handed out by write() (a superset of the reached states)
  };
  static_assert(kPageStates == 64, "one mask bit per state of a page");
  static const StateStats kUnwritten;

  std::size_t states_ = 0;
  std::vector<std::shared_ptr<Page>> pages_;
  std::uint64_t writes_ = 0;
};

}  // namespace qprio::tcp
