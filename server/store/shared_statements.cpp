#include "server/store/shared_statements.h"

namespace qprio::store {

std::string insert_project_sql(SqlDialect dialect) {
  return in_dialect("INSERT INTO projects (name, created_at) VALUES (?1, ?2) ON CONFLICT (name) DO NOTHING", dialect);
}

std::string upsert_model_sql(SqlDialect dialect) {
  return in_dialect(
      "INSERT INTO models (project_id, version, hyperparameters, cycles_seen, updated_at)"
      " VALUES (?1, ?2, ?3, ?4, ?5)"
      " ON CONFLICT (project_id) DO UPDATE SET version = excluded.version,"
      "   hyperparameters = excluded.hyperparameters, cycles_seen = excluded.cycles_seen,"
      "   updated_at = excluded.updated_at",
      dialect);
}

std::string clear_superseded_deltas_sql(SqlDialect dialect) {
  // Only the rows that hold a delta are rewritten (a PostgreSQL UPDATE writes a new row version even
  // when the value stays NULL).
  return in_dialect(
      "UPDATE cycles SET model_delta = NULL"
      " WHERE project_id = ?1 AND seq > COALESCE((SELECT seq FROM model_checkpoints WHERE project_id = ?1), 0)"
      "   AND model_delta IS NOT NULL",
      dialect);
}

std::string upsert_model_checkpoint_sql(SqlDialect dialect) {
  return in_dialect(
      "INSERT INTO model_checkpoints (project_id, model_blob, version, seq, updated_at) VALUES (?1, ?2, ?3, ?4, ?5)"
      " ON CONFLICT (project_id) DO UPDATE SET model_blob = excluded.model_blob, version = excluded.version,"
      "   seq = excluded.seq, updated_at = excluded.updated_at",
      dialect);
}

std::string upsert_change_evidence_sql(SqlDialect dialect) {
  return in_dialect(
      "INSERT INTO change_evidence (project_id, evidence, seq, updated_at) VALUES (?1, ?2, ?3, ?4)"
      " ON CONFLICT (project_id) DO UPDATE SET evidence = excluded.evidence, seq = excluded.seq,"
      "   updated_at = excluded.updated_at",
      dialect);
}

std::string upsert_served_order_sql(SqlDialect dialect) {
  return in_dialect(
      "INSERT INTO served_orders (project_id, client_id, test_order, model_version, created_at, changed_files)"
      " VALUES (?1, ?2, ?3, ?4, ?5, ?6)"
      " ON CONFLICT (project_id, client_id) DO UPDATE SET test_order = excluded.test_order,"
      "   model_version = excluded.model_version, created_at = excluded.created_at,"
      "   changed_files = excluded.changed_files",
      dialect);
}

std::string upsert_project_settings_sql(SqlDialect dialect) {
  return in_dialect(
      "INSERT INTO project_settings (project_id, full_every, updated_at) VALUES (?1, ?2, ?3)"
      " ON CONFLICT (project_id) DO UPDATE SET full_every = excluded.full_every, updated_at = excluded.updated_at",
      dialect);
}

}  // namespace qprio::store
