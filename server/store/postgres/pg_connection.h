// PgConnection: one libpq connection (RAII over PGconn*) that runs parameterised statements and
// turns every failure into a StoreError classified by SQLSTATE; PgResult (RAII over PGresult*) with
// typed column reads; PgParams, the statement parameters (text, or binary for bytea); PgTransaction,
// a BEGIN ... COMMIT scope that rolls back unless committed.
// Not thread-safe: a connection (and what it returned) is used by one thread at a time, as libpq
// requires; different connections may be used from different threads.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "server/store/records.h"
#include "server/store/store_error.h"

struct pg_conn;
struct pg_result;

namespace qprio::store::pg {

// Statement parameters $1, $2, ... in order. Values are copied, so temporaries may be passed.
class PgParams {
 public:
  PgParams& text(std::string_view value);
  PgParams& integer(std::int64_t value);
  PgParams& real(double value);
  PgParams& optional_real(const std::optional<double>& value);
  PgParams& optional_text(const std::optional<std::string>& value);
  // Sent in binary format: the bytes arrive unchanged, with no escaping (bytea).
  PgParams& bytes(std::span<const std::uint8_t> value);
  PgParams& null();

  int size() const noexcept { return static_cast<int>(values_.size()); }
  // Valid until the next call that adds a parameter.
  std::vector<const char*> pointers() const;
  const std::vector<int>& lengths() const noexcept { return lengths_; }
  const std::vector<int>& formats() const noexcept { return formats_; }

 private:
  std::vector<std::optional<std::string>> values_;
  std::vector<int> lengths_;
  std::vector<int> formats_;
};

class PgResult {
 public:
  PgResult() = default;
  explicit PgResult(pg_result* result) noexcept : result_(result) {}
  ~PgResult();
  PgResult(PgResult&& other) noexcept;
  PgResult& operator=(PgResult&& other) noexcept;
  PgResult(const PgResult&) = delete;
  PgResult& operator=(const PgResult&) = delete;

  int rows() const noexcept;
  // Rows affected by INSERT/UPDATE/DELETE.
  std::int64_t affected() const noexcept;
  bool is_null(int row, int column) const noexcept;
  // Views stay valid while the result lives. Every column arrives in text format.
  std::string_view text(int row, int column) const noexcept;
  std::int64_t integer(int row, int column) const;
  double real(int row, int column) const;
  std::optional<double> optional_real(int row, int column) const;
  // A bytea column (text format, hex encoded) decoded.
  Blob bytes(int row, int column) const;

  pg_result* raw() const noexcept { return result_; }

 private:
  pg_result* result_ = nullptr;
};

// One statement of a pipeline (PgConnection::exec_pipeline).
struct PgStatement {
  std::string sql;
  PgParams params;
  std::string context;  // what the statement does, for the error message
};

class PgConnection {
 public:
  // Connects with `conninfo` (a postgresql:// URI or key=value string). Throws StoreError:
  // unavailable when the server cannot be reached, cannot_open when it refuses us (authentication,
  // no such database).
  explicit PgConnection(const std::string& conninfo);
  ~PgConnection();
  PgConnection(PgConnection&& other) noexcept;
  PgConnection& operator=(PgConnection&& other) noexcept;
  PgConnection(const PgConnection&) = delete;
  PgConnection& operator=(const PgConnection&) = delete;

  // Runs one statement (or, without parameters, several separated by ';'). Throws StoreError whose
  // message starts with `context`.
  PgResult exec(std::string_view sql, const PgParams& params = {}, std::string_view context = {});
  // A statement without parameters or results, e.g. BEGIN.
  void run(std::string_view sql);
  // Sends every statement before reading any answer (libpq's pipeline mode): one round trip for all
  // of them, which is what a commit on a busy machine mostly waits for. Statements may not depend on
  // each other's results on the client (they may on the server: a later one sees an earlier one's
  // rows). Returns one result per statement; throws StoreError for the first that failed (the later
  // ones were skipped by the server, and an open transaction is left aborted).
  std::vector<PgResult> exec_pipeline(std::span<const PgStatement> statements);

  // False once the connection was lost: the pool then discards it instead of lending it again.
  bool healthy() const noexcept;
  // True outside any transaction (what a connection must be when it goes back to the pool).
  bool idle() const noexcept;
  // For an idle connection: false when the server has closed it meanwhile (a restart, an idle timeout,
  // a terminated backend), found without a round trip: the socket of an idle session has nothing to
  // read unless the server said goodbye. Lets the pool reconnect before a request fails on it.
  bool looks_alive() noexcept;

 private:
  [[noreturn]] void fail(pg_result* result, std::string_view context);

  pg_conn* conn_ = nullptr;
};

enum class PgTransactionMode {
  write,     // READ COMMITTED; the rows a write must serialise on are locked with FOR UPDATE
  snapshot,  // REPEATABLE READ READ ONLY: several statements see one committed snapshot
};

class PgTransaction {
 public:
  PgTransaction(PgConnection& connection, PgTransactionMode mode);
  // Rolls back unless commit() succeeded; never throws.
  ~PgTransaction();
  PgTransaction(const PgTransaction&) = delete;
  PgTransaction& operator=(const PgTransaction&) = delete;

  void commit();
  // The transaction's COMMIT ran inside a pipeline that succeeded: nothing is left to roll back.
  void committed_in_pipeline() noexcept { done_ = true; }

 private:
  PgConnection& connection_;
  bool done_ = false;
};

// SQLSTATE (five characters) -> what the caller can do about it.
StoreErrorKind kind_of_sqlstate(std::string_view sqlstate) noexcept;

}  // namespace qprio::store::pg
