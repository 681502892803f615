#include "server/store/sqlite/transaction.h"

#include <sqlite3.h>

namespace qprio::store {

Transaction::Transaction(Connection& connection, TransactionMode mode) : connection_(connection) {
  connection_.exec(mode == TransactionMode::immediate ? "BEGIN IMMEDIATE" : "BEGIN DEFERRED");
}

Transaction::~Transaction() {
  // SQLite may already have rolled back on its own (e.g. after SQLITE_FULL); only roll back an
  // open transaction, and never let a failure escape a destructor.
  if (!committed_ && sqlite3_get_autocommit(connection_.handle()) == 0) {
    sqlite3_exec(connection_.handle(), "ROLLBACK", nullptr, nullptr, nullptr);
  }
}

void Transaction::commit() {
  connection_.exec("COMMIT");
  committed_ = true;
}

}  // namespace qprio::store
