// AgentModel: the pairwise agent's learned state as plain data (its rl::PagedQTable over pair states with
// the per-state evidence counted in failing cycles, its settings, the state-encoding version), serialisable
// to bytes and back for the daemon's store. Plain copyable value.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "core/rl/paged_q_table.h"
#include "core/tcp/agent_config.h"
#include "core/tcp/byte_codec.h"
#include "core/tcp/pair_state.h"

namespace qprio::tcp {

struct AgentModel {
  // 2: the APFDc learner (one table, evidence per state, sparse blob). A version-1 blob (the seed agent's
  // two tables) decodes into a fresh, untrained model of the current kind that keeps the stored settings:
  // its values were learned for another reward over another state and cannot be translated.
  // 3 adds the change prior's evidence (change_cells, change_rule_*); a version-2 blob decodes with none.
  // 4 checksums the body by words (util::word_checksum64) instead of FNV-1a bytes, and stores only the
  // lower state of each mirrored pair (the table is antisymmetric): half the bytes a commit writes.
  // 5 stores only the settings the agent reads and each state's visit count. An older blob's settings the
  // agent no longer has are read and dropped; its states get one visit per failing cycle that reached them
  // (it counted none): their sums, which every decision reads, are exact.
  // 6 adds first_failure_diff_sum; an older blob decodes with 0 (a subset's prior follows latest_failure
  // until the cycles learned after the upgrade favour Smith's rule).
  static constexpr std::uint32_t kFormatVersion = 6;

  AgentConfig config;
  std::uint32_t encoding_version = 0;
  // The Q-learner over pair states s = (a, b), actions 1 (a first) and 0 (b first), each visit a pair of a
  // failing cycle rewarded by its APFDc effect: per state the summed reward of each action (n·Q(s, a)), its
  // visits n, the distinct failing cycles that reached it (batches) and the sum over those cycles of (that
  // cycle's gain of a first in s)^2. sum[1] − sum[0] is the summed APFDc gain of "a before b" over every pair
  // ever seen in s.
  rl::PagedQTable states;
  // Which rule the prior follows, learned over whole cycles: per failing cycle, the APFDc of the calibrated
  // Smith order (pair_state.h) minus that of the latest_failure prior's order, summed (and squared-summed,
  // for diagnosis).
  std::uint64_t rule_cycles = 0;
  double rule_diff_sum = 0.0;
  double rule_diff_sq = 0.0;
  // Which rule the prior of an order a subset is cut from follows (RankObjective::first_failure), over the
  // same cycles: per failing cycle, the share of its test time latest_failure's order spent up to its first
  // failure minus the Smith order's (metrics.h, first_failure_share), summed; positive when Smith's order
  // reached first failures sooner. Each term lies in [-1, 1].
  double first_failure_diff_sum = 0.0;
  // Runs and failures seen (every learned cycle), in all and on first runs: the calibration's FailurePrior.
  std::uint64_t runs_seen = 0;
  std::uint64_t failures_seen = 0;
  std::uint64_t first_runs_seen = 0;
  std::uint64_t first_failures_seen = 0;
  std::uint64_t pairs_trained = 0;
  std::uint64_t failing_cycles = 0;   // cycles learned that had at least one failure

  // The change prior (agent_prior.h), learned only from cycles that carried a change. Per cell (a test's
  // change level's own/co-failure/names parts x its failure-recency bucket): runs and real failures seen,
  // whose smoothed ratio is the change-calibrated failure probability.
  struct ChangeCell {
    double runs = 0.0;
    double failures = 0.0;
    friend bool operator==(const ChangeCell&, const ChangeCell&) = default;
  };
  static constexpr std::size_t kRecencyBuckets = tcp::kRecencyBuckets, kChangeParts = 2 * 4 * 4;
  static constexpr std::size_t kChangeCells = kChangeParts * kRecencyBuckets;
  std::array<ChangeCell, kChangeCells> change_cells{};
  // Which prior a cycle with a change follows, learned over the failing cycles with a change: per prior
  // (ChangePrior), the summed APFDc of its order.
  std::uint64_t change_rule_cycles = 0;
  std::array<double, 4> change_rule_sum{};
  // Derived from `states` and `config`, not part of the value (equal whatever it holds): each state's
  // decision under the evidence gate (+1 a first, -1 b first, 0 no evidence: pairwise_agent.h,
  // state_preference) and, per ordered category pair (category_pair), how many of its states have one. So
  // a ranking reads the decisions instead of testing every stored state. Kept in step by training and
  // decoding (refresh_decisions, update_decisions); `stamp` is the table's writes() they were computed at,
  // and a model whose table was written otherwise is ranked from the table itself.
  struct Decisions {
    std::vector<std::int8_t> by_state;
    std::vector<std::uint32_t> by_category_pair;
    std::uint64_t stamp = ~std::uint64_t{0};
    friend bool operator==(const Decisions&, const Decisions&) noexcept { return true; }
  };
  Decisions decisions;
  bool decisions_current() const noexcept { return decisions.stamp == states.writes(); }
  void refresh_decisions();
  // After writes to exactly `states_written` of a table whose decisions were current before them.
  void update_decisions(std::span<const std::uint32_t> states_written);

  // The smoothed failure probability of every cell (see change_cells); the project's rate before any.
  // One pass over the cells: a ranking computes it once, not per test.
  std::array<double, kChangeCells> change_probabilities() const noexcept;

  // A fresh, untrained model sized to the current encoding. Validates the config.
  static AgentModel fresh(const AgentConfig& config);
  FailurePrior failure_prior() const noexcept;

  std::vector<std::uint8_t> to_bytes() const;
  // Throws DecodeError (truncated, bad magic, unknown version, checksum or shape mismatch).
  static AgentModel from_bytes(std::span<const std::uint8_t> bytes);

  // A delta: what this model learned since `base`, the model it is a trained copy of. It holds the
  // settings and counters whole, the change cells that differ and the table's states whose values differ
  // (the lower of each mirrored pair, as the blob), found on the pages this table no longer shares with
  // `base`: so its size follows what one cycle taught, not what the model holds (a commit stores a delta
  // of a few kilobytes instead of the whole blob). For any such pair, base.apply_delta(delta) makes base
  // equal this. std::nullopt when no delta can say it (tables of another shape or state encoding) or when
  // it would be longer than `max_bytes` (a caller that would then store the whole model).
  std::optional<std::vector<std::uint8_t>> delta_bytes(const AgentModel& base,
                                                       std::size_t max_bytes = SIZE_MAX) const;
  // Applies a delta_bytes of a model whose base this model is, keeping the decisions current if they
  // were. Throws DecodeError (truncated, bad magic, unknown version, checksum, a table of another shape,
  // inconsistent values); on a throw this model is unchanged.
  void apply_delta(std::span<const std::uint8_t> delta);

  friend bool operator==(const AgentModel&, const AgentModel&) = default;
};

}  // namespace qprio::tcp
