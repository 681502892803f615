// PagedQTable: a sparse tabular Q-learner over two actions for one-step episodes in which every visit
// observes both actions' rewards (gamma 0; the pairwise agent, whose both orders of a pair are scored once
// the verdicts are known), learning by the sample-average step (q_update.h, alpha = 1/n) and counting the
// evidence a decision needs: how many batches of visits (training rounds) reached each state, and the sum of
// each batch's squared gain. States live in fixed-size pages allocated on first write and shared
// copy-on-write between copies of the table.
// Why pages: a learner that reaches a few hundred of tens of thousands of states would pay for zeros in a
// dense table, and a caller that learns on a copy (the daemon, each cycle) then copies only the pages written.
// Thread-safety: const methods may run concurrently on one table and on tables sharing pages; a non-const
// method needs exclusive access to its own table only (a shared page is cloned before it is written).
// EvidenceBatch: one open batch per thread (it uses the thread's scratch).
#pragma once

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "core/rl/q_update.h"

namespace qprio::rl {

// What the table holds of one state s.
struct StateValues {
  // Per action a: n·Q(s, a), the sum of its targets (SampleAverageStep).
  std::array<double, 2> sum{};
  // Sum over the batches that reached s of (that batch's summed gain of action 1 over action 0)^2.
  double batch_gain_sq = 0.0;
  // n: visits of s. Every visit updates both actions, so this is also each state-action's count.
  std::uint32_t visits = 0;
  std::uint32_t batches = 0;  // distinct batches that reached s

  // The sample-average Q(s, a): its targets' mean (0 when never visited).
  double q(std::size_t action) const noexcept {
    return visits == 0 ? 0.0 : sum[action] / static_cast<double>(visits);
  }
  // n·(Q(s, 1) − Q(s, 0)): the summed gain of action 1 over action 0, exact in the sums (what the sign of a
  // decision and its t-statistic over batches read).
  double gain_sum() const noexcept { return sum[1] - sum[0]; }
  friend bool operator==(const StateValues&, const StateValues&) = default;
};

class PagedQTable {
 public:
  static constexpr std::size_t kPageStates = 64;

  PagedQTable() = default;
  explicit PagedQTable(std::size_t states) : states_(states), pages_((states + kPageStates - 1) / kPageStates) {}

  std::size_t states() const noexcept { return states_; }
  // The values of state s (all zero when never written). s < states().
  const StateValues& at(std::size_t s) const noexcept {
    const Page* page = pages_[s / kPageStates].get();
    return page ? page->values[s % kPageStates] : kUnwritten;
  }
  // Writable values of state s: allocates its page, or clones it when another table shares it.
  StateValues& write(std::size_t s);

  // One visit of s: a one-step episode (its target is the reward) that observed both actions' rewards,
  // each action moved by the sample-average step.
  void learn(std::size_t s, double reward0, double reward1) {
    StateValues& v = write(s);
    const SampleAverageStep step;
    q_update(v.sum[0], StepResult{s, reward0, true}, 0.0, 0.0, step);
    q_update(v.sum[1], StepResult{s, reward1, true}, 0.0, 0.0, step);
    if (v.visits < kMaxCount) ++v.visits;
  }

  // Calls to write() since construction (copies carry the count on): what tells a cache derived from the
  // table whether the table changed since.
  std::uint64_t writes() const noexcept { return writes_; }

  // Heap bytes of the pages this table references (shared pages counted in full) and its directory.
  std::size_t memory_bytes() const noexcept;
  // Calls f(state, values) for every state some batch reached (batches > 0), in ascending state order.
  // Reads only the states ever written (a page's mask), not whole pages: a table of a few thousand reached
  // states on a megabyte or two of pages is serialized this way at every commit.
  template <class F>
  void for_each_reached(F&& f) const {
    for (std::size_t p = 0; p < pages_.size(); ++p) {
      if (!pages_[p]) continue;
      for (std::uint64_t left = pages_[p]->written; left != 0; left &= left - 1) {
        const std::size_t k = static_cast<std::size_t>(std::countr_zero(left));
        const std::size_t s = p * kPageStates + k;
        if (s < states_ && pages_[p]->values[k].batches > 0) f(s, pages_[p]->values[k]);
      }
    }
  }

  // Calls f(state, values) for every state some batch reached whose values differ from `base`'s, in
  // ascending state order, reading only the pages this table does not share with `base`: on a copy of
  // `base`, what was learned since the copy (a commit stores that, not the whole table). Tables of the
  // same number of states.
  template <class F>
  void for_each_reached_changed_since(const PagedQTable& base, F&& f) const {
    for (std::size_t p = 0; p < pages_.size(); ++p) {
      const Page* page = pages_[p].get();
      const Page* before = p < base.pages_.size() ? base.pages_[p].get() : nullptr;
      if (page == nullptr || page == before) continue;
      for (std::uint64_t left = page->written; left != 0; left &= left - 1) {
        const std::size_t k = static_cast<std::size_t>(std::countr_zero(left));
        const std::size_t s = p * kPageStates + k;
        const StateValues& v = page->values[k];
        if (s < states_ && v.batches > 0 && !(before != nullptr && before->values[k] == v)) f(s, v);
      }
    }
  }

  // Calls f(state, values) for every state on an allocated page (written or not), in ascending state
  // order: every state whose values may differ from zero.
  template <class F>
  void for_each_stored(F&& f) const {
    for (std::size_t p = 0; p < pages_.size(); ++p) {
      if (!pages_[p]) continue;
      for (std::size_t k = 0; k < kPageStates && p * kPageStates + k < states_; ++k) f(p * kPageStates + k, pages_[p]->values[k]);
    }
  }

  // Equal when every state's values are equal (an unwritten page equals a page of zeros).
  friend bool operator==(const PagedQTable& x, const PagedQTable& y) noexcept;

  static constexpr std::uint32_t kMaxCount = 0xffffffffu;  // visits and batches saturate here

 private:
  struct Page {
    std::array<StateValues, kPageStates> values{};
    std::uint64_t written = 0;  // bit k: values[k] was handed out by write() (a superset of the reached states)
  };
  static_assert(kPageStates == 64, "one mask bit per state of a page");
  static const StateValues kUnwritten;

  std::size_t states_ = 0;
  std::vector<std::shared_ptr<Page>> pages_;
  std::uint64_t writes_ = 0;
};

// One batch of visits counted as one observation of the evidence: the visits of one training round share
// its circumstances (the pairwise agent's pairs of one cycle share its failures), so a batch, not a visit,
// is the unit a standard error counts. learn() visits states as PagedQTable::learn does and adds each visit's
// gain (reward1 − reward0) to its state's gain in this batch; close() counts the batch in every state it
// reached (batches + 1, batch_gain_sq + that gain squared). Scratch is dense by state and kept per thread,
// cleared only where a batch wrote it: no allocation, no pass over the whole table per batch.
class EvidenceBatch {
 public:
  // `expected_states`: how many distinct states the batch may reach at most (reserved up front).
  EvidenceBatch(PagedQTable& table, std::size_t expected_states);
  EvidenceBatch(const EvidenceBatch&) = delete;
  EvidenceBatch& operator=(const EvidenceBatch&) = delete;

  void learn(std::uint32_t state, double reward0, double reward1);
  // Counts the batch in every state it reached and returns them, in the order first reached (valid until
  // the thread's next EvidenceBatch). Once only.
  std::span<const std::uint32_t> close();

 private:
  struct Scratch {
    std::vector<double> gain;
    std::vector<std::uint8_t> reached;
    std::vector<std::uint32_t> states;
  };
  static Scratch& scratch() noexcept;

  PagedQTable& table_;
  Scratch& scratch_;
};

}  // namespace qprio::rl
