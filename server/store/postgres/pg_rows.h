// Row lookups and row-to-record readers shared by PostgresStore's writes and reads (the PostgreSQL
// counterparts of cycle_row.h), and the JSON batches a commit sends its rows in.
// Not thread-safe: each runs on the calling thread's own connection.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "server/store/postgres/pg_connection.h"
#include "server/store/records.h"

namespace qprio::store::pg {

// The columns of an evaluation row (table alias e), in the order read_evaluation expects them.
inline constexpr std::string_view kEvaluationColumns =
    "e.apfd, e.apfdc, e.nrpa, e.source, e.first_failure_seconds, e.baseline, e.baseline_apfd, e.baseline_apfdc,"
    " e.baseline_nrpa, e.baseline_first_failure_seconds, e.change_moved_order";
// Reads the kEvaluationColumns of `row` starting at column `first`.
Evaluation read_evaluation(const PgResult& r, int row, int first);

std::optional<std::int64_t> find_project_id(PgConnection& connection, std::string_view project);
// The stored cycle $2 of the project named $1 (a project id is not needed: usable in a pipeline that
// also creates the project); read_cycle_row reads its answer.
extern const std::string kFindCycleByProjectName;
std::optional<StoredCycle> read_cycle_row(const PgResult& r, std::string_view project, std::string_view cycle_id);
std::optional<StoredCycle> find_cycle_row(PgConnection& connection, std::int64_t project_id, std::string_view project,
                                          std::string_view cycle_id);

// Lower-case hex of `bytes`, for bytea values inside a JSON batch (decode(x, 'hex') on the server).
std::string hex_of(std::span<const std::uint8_t> bytes);

// A PostgreSQL array literal ('{...}') built element by element, for one parameter of a batch that
// the statement unnests into rows: parsing typed arrays costs the server a fraction of what the same
// rows as JSON cost, which is most of a 1,000-test commit.
class ArrayLiteral {
 public:
  ArrayLiteral& text(std::string_view value);  // quoted, '"' and '\' escaped
  ArrayLiteral& integer(std::int64_t value);
  ArrayLiteral& real(double value);
  ArrayLiteral& bytes(std::span<const std::uint8_t> value);  // bytea's hex input form, quoted
  ArrayLiteral& null();
  std::string str() const { return text_ + '}'; }

 private:
  void separate();
  std::string text_ = "{";
  bool empty_ = true;
};

}  // namespace qprio::store::pg
