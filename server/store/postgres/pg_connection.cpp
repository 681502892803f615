// PgConnection, PgResult, PgParams, PgTransaction (pg_connection.h): RAII over libpq. Not thread-safe: a
// connection is used by one thread at a time.
#include "server/store/postgres/pg_connection.h"

#include <libpq-fe.h>
#include <poll.h>

#include <charconv>
#include <optional>
#include <cstring>
#include <utility>

namespace qprio::store::pg {

namespace {

std::string trimmed(const char* text) {
  std::string s = text != nullptr ? text : "";
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

// Errors and notices are ours to report; libpq would print notices to stderr.
void ignore_notice(void*, const char*) {}

// Leaves pipeline mode when the pipeline's reading ends, also on an error, where possible: a connection
// that cannot leave it is not idle, so the pool discards it.
class PipelineExit {
 public:
  explicit PipelineExit(pg_conn* conn) noexcept : conn_(conn) {}
  ~PipelineExit() {
    if (PQpipelineStatus(conn_) != PQ_PIPELINE_OFF) PQexitPipelineMode(conn_);
  }
  PipelineExit(const PipelineExit&) = delete;
  PipelineExit& operator=(const PipelineExit&) = delete;

 private:
  pg_conn* conn_;
};

int hex_value(char c) noexcept {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

}  // namespace

// ---- PgParams ----

PgParams& PgParams::text(std::string_view value) {
  values_.emplace_back(std::string(value));
  lengths_.push_back(0);
  formats_.push_back(0);
  return *this;
}

PgParams& PgParams::integer(std::int64_t value) { return text(std::to_string(value)); }

PgParams& PgParams::real(double value) {
  // Shortest text that reads back to the same double (PostgreSQL parses it exactly).
  char buffer[64];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  (void)ec;
  return text(std::string_view(buffer, static_cast<std::size_t>(end - buffer)));
}

PgParams& PgParams::optional_real(const std::optional<double>& value) { return value ? real(*value) : null(); }

PgParams& PgParams::optional_text(const std::optional<std::string>& value) { return value ? text(*value) : null(); }

PgParams& PgParams::bytes(std::span<const std::uint8_t> value) {
  values_.emplace_back(std::string(reinterpret_cast<const char*>(value.data()), value.size()));
  lengths_.push_back(static_cast<int>(value.size()));
  formats_.push_back(1);
  return *this;
}

PgParams& PgParams::null() {
  values_.emplace_back(std::nullopt);
  lengths_.push_back(0);
  formats_.push_back(0);
  return *this;
}

std::vector<const char*> PgParams::pointers() const {
  std::vector<const char*> out;
  out.reserve(values_.size());
  for (const auto& v : values_) out.push_back(v ? v->data() : nullptr);
  return out;
}

// ---- PgResult ----

PgResult::~PgResult() {
  if (result_ != nullptr) PQclear(result_);
}

PgResult::PgResult(PgResult&& other) noexcept : result_(std::exchange(other.result_, nullptr)) {}

PgResult& PgResult::operator=(PgResult&& other) noexcept {
  if (this != &other) {
    if (result_ != nullptr) PQclear(result_);
    result_ = std::exchange(other.result_, nullptr);
  }
  return *this;
}

int PgResult::rows() const noexcept { return result_ != nullptr ? PQntuples(result_) : 0; }

std::int64_t PgResult::affected() const noexcept {
  if (result_ == nullptr) return 0;
  const char* n = PQcmdTuples(result_);
  std::int64_t value = 0;
  if (n != nullptr) std::from_chars(n, n + std::strlen(n), value);
  return value;
}

bool PgResult::is_null(int row, int column) const noexcept { return PQgetisnull(result_, row, column) != 0; }

std::string_view PgResult::text(int row, int column) const noexcept {
  return std::string_view(PQgetvalue(result_, row, column), static_cast<std::size_t>(PQgetlength(result_, row, column)));
}

std::int64_t PgResult::integer(int row, int column) const {
  const std::string_view s = text(row, column);
  std::int64_t value = 0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (ec != std::errc{} || ptr != s.data() + s.size()) {
    throw StoreError(StoreErrorKind::corrupt, "PostgreSQL returned '" + std::string(s) + "' where an integer belongs");
  }
  return value;
}

double PgResult::real(int row, int column) const {
  const std::string_view s = text(row, column);
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (ec != std::errc{} || ptr != s.data() + s.size()) {
    throw StoreError(StoreErrorKind::corrupt, "PostgreSQL returned '" + std::string(s) + "' where a number belongs");
  }
  return value;
}

std::optional<double> PgResult::optional_real(int row, int column) const {
  if (is_null(row, column)) return std::nullopt;
  return real(row, column);
}

Blob PgResult::bytes(int row, int column) const {
  // bytea_output = hex (the default since PostgreSQL 9.0): "\x" and two hex digits per byte.
  const std::string_view s = text(row, column);
  if (s.size() < 2 || s[0] != '\\' || s[1] != 'x' || s.size() % 2 != 0) {
    throw StoreError(StoreErrorKind::corrupt, "PostgreSQL returned a bytea value not in hex format");
  }
  Blob out((s.size() - 2) / 2);
  for (std::size_t i = 0; i < out.size(); ++i) {
    const int hi = hex_value(s[2 + 2 * i]), lo = hex_value(s[3 + 2 * i]);
    if (hi < 0 || lo < 0) throw StoreError(StoreErrorKind::corrupt, "PostgreSQL returned a bytea value with a non-hex digit");
    out[i] = static_cast<std::uint8_t>(hi * 16 + lo);
  }
  return out;
}

// ---- PgConnection ----

PgConnection::PgConnection(const std::string& conninfo) {
  // Earlier keywords are defaults that the URI's own parameters override (libpq reads the arrays in
  // order, the expanded dbname last): a server that does not answer fails the connect in 3 s, so a
  // request gets its 503 quickly and the reconnect after an outage is not held up.
  const char* keywords[] = {"connect_timeout", "fallback_application_name", "dbname", nullptr};
  const char* values[] = {"3", "qpriod", conninfo.c_str(), nullptr};
  conn_ = PQconnectdbParams(keywords, values, 1);
  if (conn_ == nullptr) throw StoreError(StoreErrorKind::io, "cannot allocate a PostgreSQL connection");
  if (PQstatus(conn_) != CONNECTION_OK) {
    const std::string message = trimmed(PQerrorMessage(conn_));
    PQfinish(conn_);
    conn_ = nullptr;
    // libpq reports no SQLSTATE for a failed connect; a refusal by a running server names itself.
    const bool refused_by_server = message.find("password authentication failed") != std::string::npos ||
                                   message.find("does not exist") != std::string::npos ||
                                   message.find("no pg_hba.conf entry") != std::string::npos ||
                                   message.find("permission denied") != std::string::npos;
    throw StoreError(refused_by_server ? StoreErrorKind::cannot_open : StoreErrorKind::unavailable,
                     "cannot connect to PostgreSQL: " + message);
  }
  PQsetNoticeProcessor(conn_, ignore_notice, nullptr);
}

PgConnection::~PgConnection() {
  if (conn_ != nullptr) PQfinish(conn_);
}

PgConnection::PgConnection(PgConnection&& other) noexcept : conn_(std::exchange(other.conn_, nullptr)) {}

PgConnection& PgConnection::operator=(PgConnection&& other) noexcept {
  if (this != &other) {
    if (conn_ != nullptr) PQfinish(conn_);
    conn_ = std::exchange(other.conn_, nullptr);
  }
  return *this;
}

PgResult PgConnection::exec(std::string_view sql, const PgParams& params, std::string_view context) {
  const std::string statement(sql);
  PGresult* raw = nullptr;
  if (params.size() == 0) {
    raw = PQexec(conn_, statement.c_str());  // unlike PQexecParams, it runs several statements
  } else {
    const auto pointers = params.pointers();
    raw = PQexecParams(conn_, statement.c_str(), params.size(), nullptr, pointers.data(), params.lengths().data(),
                       params.formats().data(), 0);
  }
  PgResult result(raw);
  const ExecStatusType status = raw != nullptr ? PQresultStatus(raw) : PGRES_FATAL_ERROR;
  if (status == PGRES_COMMAND_OK || status == PGRES_TUPLES_OK) return result;
  fail(raw, context);
}

void PgConnection::fail(pg_result* raw, std::string_view context) {
  const char* sqlstate = raw != nullptr ? PQresultErrorField(raw, PG_DIAG_SQLSTATE) : nullptr;
  std::string detail = trimmed(raw != nullptr ? PQresultErrorMessage(raw) : PQerrorMessage(conn_));
  if (detail.empty()) detail = trimmed(PQerrorMessage(conn_));
  StoreErrorKind kind = StoreErrorKind::other;
  if (PQstatus(conn_) == CONNECTION_BAD) {
    kind = StoreErrorKind::unavailable;  // the server went away: no SQLSTATE, the connection is dead
  } else if (sqlstate != nullptr) {
    kind = kind_of_sqlstate(sqlstate);
  }
  std::string message(context.empty() ? std::string_view("PostgreSQL statement failed") : context);
  message += ": ";
  message += detail;
  if (sqlstate != nullptr) {
    message += " (SQLSTATE ";
    message += sqlstate;
    message += ")";
  }
  throw StoreError(kind, std::move(message));
}

std::vector<PgResult> PgConnection::exec_pipeline(std::span<const PgStatement> statements) {
  if (PQenterPipelineMode(conn_) != 1) fail(nullptr, "entering pipeline mode");
  const PipelineExit exit(conn_);
  std::vector<std::string> sql;
  sql.reserve(statements.size());
  for (const PgStatement& statement : statements) {
    sql.emplace_back(statement.sql);
    const auto pointers = statement.params.pointers();
    if (PQsendQueryParams(conn_, sql.back().c_str(), statement.params.size(), nullptr, pointers.data(),
                          statement.params.lengths().data(), statement.params.formats().data(), 0) != 1) {
      fail(nullptr, statement.context);
    }
  }
  if (PQpipelineSync(conn_) != 1) fail(nullptr, "sending the pipeline");
  std::vector<PgResult> results;
  results.reserve(statements.size());
  std::optional<std::size_t> failed;
  PgResult failure;
  for (std::size_t i = 0; i < statements.size(); ++i) {
    PgResult result(PQgetResult(conn_));
    // Each statement's result is followed by a null that ends it.
    while (PGresult* extra = PQgetResult(conn_)) PQclear(extra);
    const ExecStatusType status = result.raw() != nullptr ? PQresultStatus(result.raw()) : PGRES_FATAL_ERROR;
    if (!failed && status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) {
      // Later statements come back PGRES_PIPELINE_ABORTED: the first failure is the one to report.
      failed = i;
      failure = std::move(result);
      continue;
    }
    results.push_back(std::move(result));
  }
  PGresult* sync = PQgetResult(conn_);
  const bool synced = sync != nullptr && PQresultStatus(sync) == PGRES_PIPELINE_SYNC;
  if (sync != nullptr) PQclear(sync);
  if (synced && PQexitPipelineMode(conn_) != 1) fail(nullptr, "leaving pipeline mode");
  if (failed) fail(failure.raw(), statements[*failed].context);
  if (!synced) fail(nullptr, "finishing the pipeline");
  return results;
}

void PgConnection::run(std::string_view sql) { exec(sql, {}, sql); }

bool PgConnection::healthy() const noexcept { return conn_ != nullptr && PQstatus(conn_) == CONNECTION_OK; }

bool PgConnection::idle() const noexcept { return conn_ != nullptr && PQtransactionStatus(conn_) == PQTRANS_IDLE; }

bool PgConnection::looks_alive() noexcept {
  if (!healthy()) return false;
  pollfd fd{};
  fd.fd = PQsocket(conn_);
  fd.events = POLLIN;
  if (fd.fd < 0) return false;
  if (::poll(&fd, 1, 0) <= 0) return true;  // nothing arrived: the session is as we left it
  if ((fd.revents & (POLLHUP | POLLERR | POLLNVAL)) != 0) return false;
  // Something arrived on an idle session: a termination notice, then EOF. Reading it lets libpq see
  // the end of the connection.
  if (PQconsumeInput(conn_) == 0) return false;
  return PQstatus(conn_) == CONNECTION_OK;
}

// ---- PgTransaction ----

PgTransaction::PgTransaction(PgConnection& connection, PgTransactionMode mode) : connection_(connection) {
  connection_.run(mode == PgTransactionMode::snapshot ? "BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY" : "BEGIN");
}

PgTransaction::~PgTransaction() {
  if (done_ || !connection_.healthy()) return;
  try {
    connection_.run("ROLLBACK");
  } catch (...) {
    // The pool discards a connection left inside a transaction.
  }
}

void PgTransaction::commit() {
  connection_.run("COMMIT");
  done_ = true;
}

// ---- SQLSTATE ----

StoreErrorKind kind_of_sqlstate(std::string_view sqlstate) noexcept {
  if (sqlstate.size() != 5) return StoreErrorKind::other;
  const std::string_view cls = sqlstate.substr(0, 2);
  if (cls == "23") return StoreErrorKind::constraint;     // integrity constraint violation
  if (sqlstate == "21000") return StoreErrorKind::constraint;  // a row named twice in one upsert
  if (cls == "40") return StoreErrorKind::busy;           // serialization failure, deadlock: retry
  if (sqlstate == "55P03") return StoreErrorKind::busy;   // lock not available
  if (sqlstate == "57014") return StoreErrorKind::busy;   // statement timeout / cancelled
  if (cls == "08") return StoreErrorKind::unavailable;    // connection exception
  if (cls == "57") return StoreErrorKind::unavailable;    // admin shutdown, crash shutdown, cannot connect now
  if (sqlstate == "25006") return StoreErrorKind::read_only;  // read-only transaction (a standby)
  if (sqlstate == "53300") return StoreErrorKind::unavailable;  // too many connections: another moment
  if (cls == "53") return StoreErrorKind::io;             // disk full, out of memory, too many connections
  if (cls == "58") return StoreErrorKind::io;             // system error
  if (cls == "XX") return StoreErrorKind::corrupt;        // internal error, data corrupted, index corrupted
  if (cls == "22") return StoreErrorKind::invalid_argument;  // data exception
  if (cls == "28") return StoreErrorKind::cannot_open;    // invalid authorization
  if (sqlstate == "3D000") return StoreErrorKind::cannot_open;  // no such database
  return StoreErrorKind::other;
}

}  // namespace qprio::store::pg
