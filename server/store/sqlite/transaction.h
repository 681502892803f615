// Transaction: a BEGIN ... COMMIT scope on one Connection that rolls back unless commit() succeeded.
// Not thread-safe: lives on the stack of the thread that owns the connection.
#pragma once

#include "server/store/sqlite/connection.h"

namespace qprio::store {

enum class TransactionMode {
  deferred,   // takes locks as statements need them: for consistent multi-statement reads
  immediate,  // takes the write lock at BEGIN, so a busy database fails before any work is done
};

class Transaction {
 public:
  explicit Transaction(Connection& connection, TransactionMode mode = TransactionMode::immediate);
  // Rolls back when commit() was not reached or failed; never throws.
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;

  // Throws StoreError; the destructor then rolls back whatever is left of the transaction.
  void commit();
  bool committed() const noexcept { return committed_; }

 private:
  Connection& connection_;
  bool committed_ = false;
};

}  // namespace qprio::store
