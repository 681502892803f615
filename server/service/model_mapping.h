// AgentModel mapping: the one place where core types meet the store's rows — a committed ProjectModel
// rebuilt from its blobs, and the model and per-test history records a trained prioritizer commits.
// Pure functions; thread-safe for distinct arguments.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>


#include "core/tcp/agent_config.h"
#include "core/tcp/prioritizer.h"
#include "core/tcp/result.h"
#include "server/service/project_model.h"
#include "server/store/records.h"

namespace qprio::server {

// Rebuilds the prioritizer from a project's stored state (an untrained one before its first cycle): the
// model checkpoint with every later cycle's delta applied in order, and the change evidence. Throws
// tcp::DecodeError when a blob (model, delta, history or change evidence) cannot be decoded or a cycle
// after the checkpoint lacks its delta: the caller repairs the project (model_repair.h).
ProjectModel project_model_from(store::ProjectState state);

// The model row of a prioritizer committed as `version`. With `evidence` false the change evidence is
// left out (ModelRecord::change_evidence empty: the stored one stays), for a cycle that taught it
// nothing: its blob is only serialised and written when it changed. With `whole_model` false the
// model's blob is left out too, for a commit that stores the model's delta (NewCycle::model_delta).
store::ModelRecord model_record(const tcp::Prioritizer& prioritizer, std::uint64_t version, bool evidence = true,
                                bool whole_model = true);

// The history rows of the tests of one cycle, after the prioritizer has learned it, each with the test's
// id in it (TestHistoryRecord::model_id: restoring in that order keeps the change evidence's test ids).
std::vector<store::TestHistoryRecord> history_records(const tcp::Prioritizer& prioritizer,
                                                      std::span<const tcp::MergedResult> cycle);

// The settings the agent reads, as JSON text: stored beside the model blob and shown by the dashboard.
std::string hyperparameters_text(const tcp::AgentConfig& config);

}  // namespace qprio::server
