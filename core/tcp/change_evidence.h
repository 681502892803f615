// ChangeEvidence: what one project's history says about which changes break which tests: per changed
// file and per directory of one ("keys", ChangeSet::keys), the decayed, weighted number of cycles that
// changed it, and per (key, test) the same count over the cycles in which that test also failed for real.
// Their ratio is the co-failure rate the change signals read (change_signals.h); a file never changed
// before borrows its directories' rates. Decay counts changes of the key, not cycles: a file changed
// twice a year keeps its evidence as long as one changed every day.
// Bounded: at most kMaxKeys keys and kMaxLinks (key, test) links; beyond either, the least useful
// entries go (keys changed least, links with the lowest decayed failure count), so memory and the blob
// stay bounded on a project of any age. A copyable value whose per-key link lists are shared between
// copies until one of them learns a change of that key (the daemon learns every cycle on a copy, which
// then copies the flat key tables, never the links). Not thread-safe for writers; const methods may run
// concurrently, also on copies sharing lists.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/tcp/change_set.h"
#include "core/util/interned_names.h"

namespace qprio::tcp {

class ChangeEvidence {
 public:
  static constexpr std::uint32_t kFormatVersion = 1;
  static constexpr std::size_t kMaxKeys = 200'000;
  static constexpr std::size_t kMaxLinks = 1'000'000;
  // Weight of a key's change k changes ago: 0.95^k, a half-life of about 14 changes of that key.
  static constexpr double kDecay = 0.95;

  // What a key says about one test: `failed` of the `changed` (weighted, decayed) cycles that changed
  // the key saw the test fail.
  struct Rate {
    double failed = 0.0;
    double changed = 0.0;
    // The same undecayed and unweighted, for people: "failed `failures` of the `changes` times it changed".
    std::uint32_t failures = 0;
    std::uint32_t changes = 0;
    // The co-failure rate, shrunk toward 0 by one cycle of no failure: one failure in one change is 0.5.
    double value() const noexcept { return changed > 0.0 ? failed / (changed + 1.0) : 0.0; }
  };

  bool empty() const noexcept { return keys_.size() == 0; }
  std::size_t keys() const noexcept { return keys_.size(); }
  std::size_t links() const noexcept { return link_count_; }
  // Cycles with changes learned.
  std::uint64_t cycles() const noexcept { return cycles_; }

  // Learns one finished cycle: every key of `changes` was changed once more (weight
  // changes.evidence_weight()), and each test in `failing` (dense test ids, Prioritizer::TestId) failed
  // for real with it. A change with no keys (none, or too many files) teaches nothing.
  void learn(const ChangeSet& changes, std::span<const std::uint32_t> failing);

  // For each key of `changes` the evidence has, calls f(test id, Rate, key) for every test it links.
  template <class F>
  void for_each_link(const ChangeSet& changes, F&& f) const;

  // The rate of one (key, test); zero when the evidence has none.
  Rate rate(std::string_view key, std::uint32_t test) const noexcept;

  // Heap bytes held (capacities): what the model cache counts.
  std::size_t memory_bytes() const noexcept;

  std::vector<std::uint8_t> to_bytes() const;
  // Throws DecodeError (truncated, bad magic, unknown version, checksum or shape mismatch).
  static ChangeEvidence from_bytes(std::span<const std::uint8_t> bytes);

  friend bool operator==(const ChangeEvidence& x, const ChangeEvidence& y) noexcept;

 private:
  struct KeyStats {
    double changed = 0.0;           // decayed, weighted changes of the key, as of its latest change
    std::uint32_t occurrences = 0;  // changes of the key learned (the decay clock)
    friend bool operator==(const KeyStats&, const KeyStats&) = default;
  };
  struct Link {
    std::uint32_t test = 0;
    std::uint32_t stamp = 0;  // the key's occurrences when `failed` was last brought up to date
    std::uint32_t failures = 0;  // undecayed count
    double failed = 0.0;
    friend bool operator==(const Link&, const Link&) = default;
  };
  double current_failed(const KeyStats& key, const Link& link) const noexcept;
  void prune();
  using Links = std::vector<Link>;
  // Key `id`'s links with this change's failing tests (sorted, distinct) merged in: existing links brought
  // up to date and counted once more, new ones added (counted in link_count_).
  Links links_with_failures(std::uint32_t id, std::span<const std::uint32_t> tests, double weight);
  // The links kept under the key `id` by prune: those above `floor`, and of those at it the first
  // `at_floor_allowed` (consumed), in test order.
  Links links_kept(std::uint32_t id, double floor, std::size_t& at_floor_allowed) const;

  static const Links kNoLinks;
  const Links& links_of(std::uint32_t id) const noexcept { return links_[id] ? *links_[id] : kNoLinks; }

  util::InternedNames keys_;
  std::vector<KeyStats> stats_;                       // by key id
  std::vector<std::shared_ptr<const Links>> links_;  // by key id, sorted by test; null: none
  std::size_t link_count_ = 0;
  std::uint64_t cycles_ = 0;
};

template <class F>
void ChangeEvidence::for_each_link(const ChangeSet& changes, F&& f) const {
  if (empty()) return;
  for (const std::string& key : changes.keys()) {
    const std::uint32_t id = keys_.find(key);
    if (id == util::InternedNames::kAbsent) continue;
    const KeyStats& k = stats_[id];
    for (const Link& link : links_of(id))
      f(link.test, Rate{current_failed(k, link), k.changed, link.failures, k.occurrences}, std::string_view(key));
  }
}

}  // namespace qprio::tcp
