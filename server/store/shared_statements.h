// The writes both backends run with the same statement text (spelled per SqlDialect, sql_dialect.h): a
// project created on first use, the model, model-checkpoint and change-evidence writes of a commit or a repair, a served
// order, a project's settings. Each function names its parameters. Pure functions; safe from any thread.
#pragma once

#include <string>

#include "server/store/sql_dialect.h"

namespace qprio::store {

// ?1 name, ?2 created_at; does nothing for a project that exists.
std::string insert_project_sql(SqlDialect dialect);
// ?1 project id, ?2 version, ?3 hyperparameters, ?4 cycles seen, ?5 updated_at. The blob is not in the
// models row (schema 12 / PostgreSQL 7): it is the checkpoint's, below.
std::string upsert_model_sql(SqlDialect dialect);
// ?1 project id: the model deltas of the project's cycles after its stored checkpoint (all its cycles
// without one) set to NULL, before a new checkpoint supersedes them. A range of the (project_id, seq)
// index from the old checkpoint's seq: the cycles since the last checkpoint, not the project's history.
std::string clear_superseded_deltas_sql(SqlDialect dialect);
// ?1 project id, ?2 model blob, ?3 its model version, ?4 the seq of the newest cycle it includes,
// ?5 updated_at.
std::string upsert_model_checkpoint_sql(SqlDialect dialect);
// ?1 project id, ?2 evidence blob, ?3 the seq of the newest cycle it includes, ?4 updated_at.
std::string upsert_change_evidence_sql(SqlDialect dialect);
// ?1 project id, ?2 cycle id, ?3 order (JSON), ?4 model version, ?5 created_at, ?6 changed files (JSON or NULL).
std::string upsert_served_order_sql(SqlDialect dialect);
// ?1 project id, ?2 full_every, ?3 updated_at.
std::string upsert_project_settings_sql(SqlDialect dialect);

}  // namespace qprio::store
