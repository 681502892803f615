// AgentModel mapping: the one place where core types meet the store's rows — a committed ProjectModel
// rebuilt from its blobs, and the model and per-test history records a trained prioritizer commits.
// Pure functions; thread-safe for distinct arguments.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/tcp/agent_config.h"
#include "core/tcp/prioritizer.h"
#include "core/tcp/result.h"
#include "server/project_model.h"
#include "server/store/records.h"

namespace qprio::server {

// Rebuilds the prioritizer from a project's stored state (an untrained one before its first cycle).
// Throws tcp::DecodeError when a blob cannot be decoded.
ProjectModel project_model_from(store::ProjectState state);

// The model row of a prioritizer committed as `version`.
store::ModelRecord model_record(const tcp::Prioritizer& prioritizer, std::uint64_t version);

// The history rows of the tests of one cycle, after the prioritizer has learned it.
std::vector<store::TestHistoryRecord> history_records(const tcp::Prioritizer& prioritizer,
                                                      std::span<const tcp::MergedResult> cycle);

// The agent's hyperparameters as JSON, for inspection (stored beside the model blob).
nlohmann::json hyperparameters_json(const tcp::AgentConfig& config);

}  // namespace qprio::server
