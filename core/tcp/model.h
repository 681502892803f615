// Model: the pairwise agent's learned state as plain data (Q-tables, visit counts, hyperparameters, the
// state-encoding version), serialisable to bytes and back for the daemon's store. Plain copyable value.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "core/rl/q_table.h"
#include "core/tcp/agent_config.h"
#include "core/tcp/byte_codec.h"

namespace qprio::tcp {

struct Model {
  static constexpr std::uint32_t kFormatVersion = 1;

  AgentConfig config;
  std::uint32_t encoding_version = 0;
  // split_tables: `failure` learns the failure reward over failure states and `duration` the tie reward over
  // duration states. Joint: `failure` holds failure x duration states and the whole reward; `duration` is empty.
  rl::QTable failure;
  rl::QTable duration;
  std::vector<std::uint32_t> failure_visits;   // per (state, action), same layout as the table
  std::vector<std::uint32_t> duration_visits;
  std::uint64_t pairs_trained = 0;

  // A fresh, untrained model sized to the current encoding. Validates the config.
  static Model fresh(const AgentConfig& config);

  std::vector<std::uint8_t> to_bytes() const;
  // Throws DecodeError (truncated, bad magic, wrong version, checksum or shape mismatch).
  static Model from_bytes(std::span<const std::uint8_t> bytes);

  friend bool operator==(const Model&, const Model&) = default;
};

}  // namespace qprio::tcp
