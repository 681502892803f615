#include "server/store/sqlite/model_rows.h"

#include <string>

#include "server/store/shared_statements.h"

namespace qprio::store {

std::uint64_t stored_model_version(Connection& writer, std::int64_t project_id) {
  auto s = writer.cached("SELECT version FROM models WHERE project_id = ?1");
  s->bind_int(1, project_id);
  return s->step() ? static_cast<std::uint64_t>(s->column_int(0)) : 0;
}

void upsert_model_row(Connection& writer, std::int64_t project_id, const ModelRecord& model, std::int64_t now) {
  static const std::string sql = upsert_model_sql(SqlDialect::sqlite);
  auto s = writer.cached(sql);
  s->bind_int(1, project_id)
      .bind_int(2, static_cast<std::int64_t>(model.version))
      .bind_text(3, model.hyperparameters)
      .bind_int(4, static_cast<std::int64_t>(model.cycles_seen))
      .bind_int(5, now);
  s->run();
}

void write_model_checkpoint(Connection& writer, std::int64_t project_id, const ModelRecord& model, std::int64_t seq,
                            std::int64_t now) {
  // First: the clearing finds the superseded cycles by the old checkpoint's seq.
  static const std::string clear_sql = clear_superseded_deltas_sql(SqlDialect::sqlite);
  auto clear = writer.cached(clear_sql);
  clear->bind_int(1, project_id);
  clear->run();
  static const std::string sql = upsert_model_checkpoint_sql(SqlDialect::sqlite);
  auto s = writer.cached(sql);
  s->bind_int(1, project_id)
      .bind_blob(2, model.model_blob)
      .bind_int(3, static_cast<std::int64_t>(model.version))
      .bind_int(4, seq)
      .bind_int(5, now);
  s->run();
}

void upsert_change_evidence(Connection& writer, std::int64_t project_id, std::span<const std::uint8_t> evidence,
                            std::int64_t seq, std::int64_t now) {
  static const std::string sql = upsert_change_evidence_sql(SqlDialect::sqlite);
  auto s = writer.cached(sql);
  s->bind_int(1, project_id).bind_blob(2, evidence).bind_int(3, seq).bind_int(4, now);
  s->run();
}

}  // namespace qprio::store
