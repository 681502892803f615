#include "server/store/postgres/pg_rows.h"

#include <charconv>

#include "server/store/evaluation_columns.h"
#include "server/store/shared_statements.h"
#include "server/store/verdict_text.h"

namespace qprio::store::pg {

Evaluation read_evaluation(const PgResult& r, int row, int first) {
  Evaluation e;
  e.apfd = r.optional_real(row, first);
  e.apfdc = r.optional_real(row, first + 1);
  e.nrpa = r.optional_real(row, first + 2);
  e.source = source_from_column(r.text(row, first + 3));
  e.first_failure_seconds = r.optional_real(row, first + 4);
  if (!r.is_null(row, first + 5)) {
    BaselineEvaluation b;
    b.name = std::string(r.text(row, first + 5));
    b.scores.apfd = r.optional_real(row, first + 6);
    b.scores.apfdc = r.optional_real(row, first + 7);
    b.scores.nrpa = r.optional_real(row, first + 8);
    b.scores.first_failure_seconds = r.optional_real(row, first + 9);
    e.baseline = std::move(b);
  }
  if (!r.is_null(row, first + 10)) e.change_moved_order = r.integer(row, first + 10) != 0;
  return e;
}

ResultRecord read_result(const PgResult& r, int row, int first) {
  ResultRecord out;
  out.test = std::string(r.text(row, first));
  out.verdict = verdict_from_column(r.text(row, first + 1));
  out.duration = r.real(row, first + 2);
  out.flaky = r.integer(row, first + 3) != 0;
  out.runs = static_cast<std::uint32_t>(r.integer(row, first + 4));
  return out;
}

ProjectCounts read_counts(const PgResult& r, int row) {
  ProjectCounts counts;
  counts.project = std::string(r.text(row, 0));
  counts.cycles = static_cast<std::uint64_t>(r.integer(row, 1));
  counts.tests = static_cast<std::uint64_t>(r.integer(row, 2));
  counts.failures = static_cast<std::uint64_t>(r.integer(row, 3));
  counts.model_version = static_cast<std::uint64_t>(r.integer(row, 4));
  if (!r.is_null(row, 5)) counts.last_cycle = std::string(r.text(row, 5));
  return counts;
}

std::optional<std::int64_t> find_project_id(PgConnection& connection, std::string_view project) {
  const PgResult r = connection.exec("SELECT id FROM projects WHERE name = $1", PgParams().text(project), "finding the project");
  if (r.rows() == 0) return std::nullopt;
  return r.integer(0, 0);
}

std::int64_t ensure_project_row(PgConnection& connection, std::string_view project, std::int64_t now) {
  static const std::string sql = insert_project_sql(SqlDialect::postgres);
  connection.exec(sql, PgParams().text(project).integer(now), "creating the project");
  return *find_project_id(connection, project);
}

std::uint64_t newest_seq(PgConnection& connection, std::int64_t project_id) {
  return static_cast<std::uint64_t>(connection
                                        .exec("SELECT COALESCE(MAX(seq), 0) FROM cycles WHERE project_id = $1",
                                              PgParams().integer(project_id), "reading the newest cycle")
                                        .integer(0, 0));
}

PgParams model_params(std::int64_t project_id, const ModelRecord& model, std::int64_t now) {
  PgParams params;
  params.integer(project_id)
      .integer(static_cast<std::int64_t>(model.version))
      .text(model.hyperparameters)
      .integer(static_cast<std::int64_t>(model.cycles_seen))
      .integer(now);
  return params;
}

PgParams model_checkpoint_params(std::int64_t project_id, const ModelRecord& model, std::int64_t seq, std::int64_t now) {
  PgParams params;
  params.integer(project_id).bytes(model.model_blob).integer(static_cast<std::int64_t>(model.version)).integer(seq).integer(now);
  return params;
}

namespace {
const std::string kCycleColumns =
    "SELECT c.seq, c.content_hash, c.tests, c.failures, c.model_version, c.created_at,"
    "       e.cycle_id IS NOT NULL, " + std::string(kEvaluationColumns) +
    "  FROM cycles c LEFT JOIN evaluations e ON e.cycle_id = c.id";
}  // namespace

const std::string kFindCycleByProjectName =
    kCycleColumns + " WHERE c.project_id = (SELECT id FROM projects WHERE name = $1) AND c.client_id = $2";

std::optional<StoredCycle> read_cycle_row(const PgResult& r, std::string_view project, std::string_view client_id) {
  if (r.rows() == 0) return std::nullopt;
  StoredCycle cycle;
  cycle.project = std::string(project);
  cycle.client_id = std::string(client_id);
  cycle.seq = static_cast<std::uint64_t>(r.integer(0, 0));
  cycle.content_hash = std::string(r.text(0, 1));
  cycle.tests = static_cast<std::uint32_t>(r.integer(0, 2));
  cycle.failures = static_cast<std::uint32_t>(r.integer(0, 3));
  cycle.model_version = static_cast<std::uint64_t>(r.integer(0, 4));
  cycle.created_at_ms = r.integer(0, 5);
  if (r.text(0, 6) == "t") cycle.evaluation = read_evaluation(r, 0, 7);
  return cycle;
}

std::optional<StoredCycle> find_cycle_row(PgConnection& connection, std::int64_t project_id, std::string_view project,
                                          std::string_view client_id) {
  static const std::string sql = kCycleColumns + " WHERE c.project_id = $1 AND c.client_id = $2";
  return read_cycle_row(connection.exec(sql, PgParams().integer(project_id).text(client_id), "finding the cycle"), project,
                        client_id);
}

std::string hex_of(std::span<const std::uint8_t> bytes) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out;
  out.resize(bytes.size() * 2);
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    out[2 * i] = kDigits[bytes[i] >> 4];
    out[2 * i + 1] = kDigits[bytes[i] & 0x0f];
  }
  return out;
}

void ArrayLiteral::separate() {
  if (!empty_) text_ += ',';
  empty_ = false;
}

ArrayLiteral& ArrayLiteral::text(std::string_view value) {
  separate();
  text_ += '"';
  for (const char c : value) {
    if (c == '"' || c == '\\') text_ += '\\';
    text_ += c;
  }
  text_ += '"';
  return *this;
}

ArrayLiteral& ArrayLiteral::integer(std::int64_t value) {
  separate();
  text_ += std::to_string(value);
  return *this;
}

ArrayLiteral& ArrayLiteral::real(double value) {
  separate();
  char buffer[64];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  (void)ec;
  text_.append(buffer, static_cast<std::size_t>(end - buffer));
  return *this;
}

ArrayLiteral& ArrayLiteral::null() {
  separate();
  text_ += "NULL";
  return *this;
}

}  // namespace qprio::store::pg
