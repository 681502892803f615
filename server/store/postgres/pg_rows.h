// Row lookups and row-to-record readers shared by PostgresStore's writes and reads (the PostgreSQL
// counterparts of sqlite/cycle_row.h), the parameters of a model row and of its checkpoint, and the array
// literals a commit sends its rows in. Not thread-safe: each runs on the calling thread's own connection.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "server/store/postgres/pg_connection.h"
#include "server/store/records.h"

namespace qprio::store::pg {

// Reads the kEvaluationColumns (evaluation_columns.h) of `row` starting at column `first`.
Evaluation read_evaluation(const PgResult& r, int row, int first);
// Reads a result row's test name, verdict, duration, flaky and runs starting at column `first`.
ResultRecord read_result(const PgResult& r, int row, int first);
// Reads the kCountsColumns (project_overview.h) of `row` starting at column 0.
ProjectCounts read_counts(const PgResult& r, int row);

std::optional<std::int64_t> find_project_id(PgConnection& connection, std::string_view project);
// The project's id, creating its row (stamped `now`) on first use. Inside the caller's write transaction.
std::int64_t ensure_project_row(PgConnection& connection, std::string_view project, std::int64_t now);
// The seq of the project's newest cycle; 0 without cycles.
std::uint64_t newest_seq(PgConnection& connection, std::int64_t project_id);
// The parameters of upsert_model_sql (shared_statements.h) for the project's model, stamped `now`.
PgParams model_params(std::int64_t project_id, const ModelRecord& model, std::int64_t now);
// The parameters of upsert_model_checkpoint_sql: the model's blob and version as of cycle `seq`.
PgParams model_checkpoint_params(std::int64_t project_id, const ModelRecord& model, std::int64_t seq, std::int64_t now);
// The stored cycle $2 of the project named $1 (a project id is not needed: usable in a pipeline that
// also creates the project); read_cycle_row reads its answer.
extern const std::string kFindCycleByProjectName;
std::optional<StoredCycle> read_cycle_row(const PgResult& r, std::string_view project, std::string_view client_id);
std::optional<StoredCycle> find_cycle_row(PgConnection& connection, std::int64_t project_id, std::string_view project,
                                          std::string_view client_id);

// Lower-case hex of `bytes`, for bytea values inside a JSON batch (decode(x, 'hex') on the server) and
// an array literal.
std::string hex_of(std::span<const std::uint8_t> bytes);

// A PostgreSQL array literal ('{...}') built element by element, for one parameter of a batch that
// the statement unnests into rows: parsing typed arrays costs the server a fraction of what the same
// rows as JSON cost, which is most of a 1,000-test commit.
class ArrayLiteral {
 public:
  ArrayLiteral& text(std::string_view value);  // quoted, '"' and '\' escaped
  ArrayLiteral& integer(std::int64_t value);
  ArrayLiteral& real(double value);
  ArrayLiteral& null();
  std::string str() const { return text_ + '}'; }

 private:
  void separate();
  std::string text_ = "{";
  bool empty_ = true;
};

}  // namespace qprio::store::pg
