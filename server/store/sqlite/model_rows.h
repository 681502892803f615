// The model rows of a SQLite project as a commit and a repair write them: the committed model's version,
// the models row, the model's checkpoint row (model_checkpoints, schema 12) and the change evidence's
// checkpoint row (change_evidence, schema 8).
// Not thread-safe: runs on the writer connection, inside the caller's write transaction.
#pragma once

#include <cstdint>
#include <span>

#include "server/store/records.h"
#include "server/store/sqlite/connection.h"

namespace qprio::store {

// The version of the project's committed model; 0 without one.
std::uint64_t stored_model_version(Connection& writer, std::int64_t project_id);
// Writes the project's models row (version, hyperparameters, cycles seen) stamped `now`; not the blob.
void upsert_model_row(Connection& writer, std::int64_t project_id, const ModelRecord& model, std::int64_t now);
// Writes `model.model_blob` (as given, also empty) as the project's checkpoint as of cycle `seq` with
// `model.version`, after clearing the deltas of the cycles after the checkpoint it replaces.
void write_model_checkpoint(Connection& writer, std::int64_t project_id, const ModelRecord& model, std::int64_t seq,
                            std::int64_t now);
// Writes the project's change evidence as of cycle `seq` (an empty blob is stored as given).
void upsert_change_evidence(Connection& writer, std::int64_t project_id, std::span<const std::uint8_t> evidence,
                            std::int64_t seq, std::int64_t now);

}  // namespace qprio::store
