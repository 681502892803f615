// The RAII SQLite wrappers: Connection, Statement, Transaction, and StoreError classification.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "server/store/sqlite/connection.h"
#include "server/store/store_error.h"
#include "server/store/sqlite/transaction.h"
#include "tests/support/store_fixture.h"

namespace qprio::store {
namespace {

using qprio::testing::TempDir;

std::int64_t count(Connection& c) {
  auto s = c.prepare("SELECT count(*) FROM t");
  s.step();
  return s.column_int(0);
}

class StoreSqlite : public ::testing::Test {
 protected:
  void SetUp() override { c_.exec("CREATE TABLE t (k TEXT PRIMARY KEY, v BLOB, n INTEGER CHECK (n >= 0))"); }
  TempDir dir_;
  Connection c_{dir_.file("w.db"), {}};
};

TEST_F(StoreSqlite, TransactionRollsBackUnlessCommitted) {
  {
    Transaction tx(c_);
    c_.exec("INSERT INTO t VALUES ('a', NULL, 1)");
    EXPECT_EQ(count(c_), 1);
  }
  EXPECT_EQ(count(c_), 0);
  {
    Transaction tx(c_);
    c_.exec("INSERT INTO t VALUES ('a', NULL, 1)");
    tx.commit();
    EXPECT_TRUE(tx.committed());
  }
  EXPECT_EQ(count(c_), 1);
}

TEST_F(StoreSqlite, TransactionRollsBackWhenAnExceptionUnwinds) {
  try {
    Transaction tx(c_);
    c_.exec("INSERT INTO t VALUES ('a', NULL, 1)");
    c_.exec("INSERT INTO t VALUES ('b', NULL, -1)");  // CHECK fails
    tx.commit();
    FAIL() << "a CHECK violation did not throw";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::constraint);
    EXPECT_NE(std::string(e.what()).find("CHECK constraint failed"), std::string::npos) << e.what();
  }
  EXPECT_EQ(count(c_), 0);
}

TEST_F(StoreSqlite, UniqueViolationIsAConstraintErrorWithSqliteCode) {
  c_.exec("INSERT INTO t VALUES ('a', NULL, 1)");
  try {
    c_.exec("INSERT INTO t VALUES ('a', NULL, 2)");
    FAIL() << "a duplicate key was accepted";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::constraint);
    EXPECT_EQ(e.sqlite_code(), 1555);  // SQLITE_CONSTRAINT_PRIMARYKEY
    EXPECT_NE(std::string(e.what()).find("t.k"), std::string::npos) << e.what();
  }
}

TEST_F(StoreSqlite, BindsRoundTripIncludingEmptyTextAndBlob) {
  auto insert = c_.prepare("INSERT INTO t VALUES (?1, ?2, ?3)");
  const std::vector<std::uint8_t> bytes = {0, 1, 2, 255};
  insert.bind_text(1, "").bind_blob(2, std::vector<std::uint8_t>{}).bind_int(3, 0);
  insert.run();
  insert.reset();
  insert.bind_text(1, "x").bind_blob(2, bytes).bind_null(3);
  insert.run();

  auto empty = c_.prepare("SELECT k IS NULL, v IS NULL, length(v) FROM t WHERE k = ''");
  ASSERT_TRUE(empty.step());
  EXPECT_EQ(empty.column_int(0), 0);  // '' is not NULL
  EXPECT_EQ(empty.column_int(1), 0);
  EXPECT_EQ(empty.column_int(2), 0);

  auto full = c_.prepare("SELECT v, n FROM t WHERE k = 'x'");
  ASSERT_TRUE(full.step());
  const auto blob = full.column_blob(0);
  EXPECT_EQ(std::vector<std::uint8_t>(blob.begin(), blob.end()), bytes);
  EXPECT_TRUE(full.is_null(1));
  EXPECT_FALSE(full.step());
}

TEST_F(StoreSqlite, PrepareRejectsMoreThanOneStatement) {
  try {
    c_.prepare("SELECT 1; SELECT 2");
    FAIL() << "two statements were prepared as one";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::invalid_argument);
  }
  EXPECT_NO_THROW(c_.prepare("SELECT 1;  \n"));
}

TEST_F(StoreSqlite, SyntaxErrorNamesTheStatement) {
  try {
    c_.prepare("SELEKT 1");
    FAIL() << "a syntax error was prepared";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("SELEKT"), std::string::npos) << e.what();
  }
}

TEST_F(StoreSqlite, CachedStatementIsResetAfterUse) {
  c_.exec("INSERT INTO t VALUES ('a', NULL, 1), ('b', NULL, 2)");
  for (int round = 0; round < 3; ++round) {
    auto s = c_.cached("SELECT k FROM t ORDER BY k");
    ASSERT_TRUE(s->step());
    EXPECT_EQ(s->column_text(0), "a");  // starts from the first row each time: the last use was reset
  }
}

TEST_F(StoreSqlite, ReadOnlyConnectionRefusesWrites) {
  ConnectionOptions options;
  options.read_only = true;
  Connection reader(dir_.file("w.db"), options);
  try {
    reader.exec("INSERT INTO t VALUES ('z', NULL, 1)");
    FAIL() << "a read-only connection wrote";
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::read_only);
  }
}

}  // namespace
}  // namespace qprio::store
