// PostgresStore's side of copying a database: every table read in one snapshot through a cursor (a
// large history never sits in memory whole), and an import that batches rows into multi-row INSERTs
// of one transaction, then moves the id sequences past the copied ids.
#include <string>

#include "server/store/postgres/pg_snapshot.h"
#include "server/store/postgres/postgres_store.h"

namespace qprio::store {

using pg::PgParams;
using pg::PgResult;
using pg::PgTransaction;
using pg::PgTransactionMode;

namespace {

constexpr int kFetchRows = 5000;
constexpr std::size_t kInsertRows = 500;  // x at most 15 columns (cycles), far below the 65,535 parameters allowed

std::string column_list(const TableSpec& table) {
  std::string list;
  for (std::size_t i = 0; i < table.columns.size(); ++i) {
    if (i) list += ", ";
    list += table.columns[i].name;
  }
  return list;
}

class PostgresRowImport final : public RowImport {
 public:
  explicit PostgresRowImport(pg::PgPool::Lease lease) : lease_(std::move(lease)), transaction_(*lease_, PgTransactionMode::write) {
    if (lease_->exec("SELECT count(*) FROM projects", {}, "checking the destination").integer(0, 0) > 0) {
      throw StoreError(StoreErrorKind::invalid_argument, "the destination database already holds projects; copy into an empty one");
    }
  }

  void row(const TableSpec& table, Row row) override {
    if (table_ != nullptr && table_ != &table) flush();
    table_ = &table;
    pending_.push_back(std::move(row));
    if (pending_.size() >= kInsertRows) flush();
  }

  void commit() override {
    flush();
    for (const char* table : {"projects", "tests", "cycles"}) {
      std::string sql = "SELECT setval(pg_get_serial_sequence('";
      sql += table;
      sql += "', 'id'), COALESCE(max(id), 0) + 1, false) FROM ";
      sql += table;
      lease_->exec(sql, {}, "moving the id sequence past the copied rows");
    }
    transaction_.commit();
  }

 private:
  void flush() {
    if (pending_.empty()) return;
    // Built by appending: GCC 12 reports a false -Wrestrict for "literal" + std::string.
    std::string sql = "INSERT INTO ";
    sql += table_->name;
    sql += " (";
    sql += column_list(*table_);
    sql += ") VALUES ";
    PgParams params;
    int n = 0;
    for (std::size_t r = 0; r < pending_.size(); ++r) {
      sql += r ? ", (" : "(";
      for (std::size_t i = 0; i < pending_[r].size(); ++i) {
        if (i) sql += ", ";
        sql += '$';
        sql += std::to_string(++n);
        const Value& v = pending_[r][i];
        if (std::holds_alternative<std::monostate>(v)) {
          params.null();
        } else if (const auto* k = std::get_if<std::int64_t>(&v)) {
          params.integer(*k);
        } else if (const auto* d = std::get_if<double>(&v)) {
          params.real(*d);
        } else if (const auto* t = std::get_if<std::string>(&v)) {
          params.text(*t);
        } else {
          params.bytes(std::get<Blob>(v));
        }
        // Parameters are typed by their column; a NULL or text one needs no cast.
      }
      sql += ")";
    }
    lease_->exec(sql, params, "copying rows into " + std::string(table_->name));
    pending_.clear();
  }

  pg::PgPool::Lease lease_;
  PgTransaction transaction_;
  const TableSpec* table_ = nullptr;
  std::vector<Row> pending_;
};


// Row `i` of a FETCH of `table`'s columns.
Row read_row(const PgResult& r, int i, const TableSpec& table) {
  Row row;
  row.reserve(table.columns.size());
  for (std::size_t k = 0; k < table.columns.size(); ++k) {
    const int column = static_cast<int>(k);
    if (r.is_null(i, column)) {
      row.emplace_back(std::monostate{});
      continue;
    }
    switch (table.columns[k].type) {
      case ColumnType::integer: row.emplace_back(r.integer(i, column)); break;
      case ColumnType::real: row.emplace_back(r.real(i, column)); break;
      case ColumnType::boolean: row.emplace_back(std::int64_t{r.text(i, column) == "t" ? 1 : 0}); break;
      case ColumnType::text: row.emplace_back(std::string(r.text(i, column))); break;
      case ColumnType::blob: row.emplace_back(r.bytes(i, column)); break;
    }
  }
  return row;
}

// Every row of `table` to `sink`, kFetchRows at a time through a cursor of the caller's snapshot.
void export_table(pg::PgConnection& c, const TableSpec& table, RowSink& sink) {
  std::string declare = "DECLARE copy_rows NO SCROLL CURSOR FOR SELECT ";
  declare += column_list(table);
  declare += " FROM ";
  declare += table.name;
  declare += " ORDER BY ";
  declare += table.order_by;
  c.run(declare);
  for (;;) {
    const PgResult r = c.exec("FETCH " + std::to_string(kFetchRows) + " FROM copy_rows", {}, "reading " + std::string(table.name));
    for (int i = 0; i < r.rows(); ++i) sink.row(table, read_row(r, i, table));
    if (r.rows() < kFetchRows) break;
  }
  c.run("CLOSE copy_rows");
}

}  // namespace

void PostgresStore::export_rows(RowSink& sink) const {
  pg::in_snapshot(queries_, [&](pg::PgConnection& c) {
    for (const TableSpec& table : copied_tables()) export_table(c, table, sink);
  });
}

std::unique_ptr<RowImport> PostgresStore::import_rows() {
  // Imported rows bring their own ids: nothing cached before may describe them.
  test_ids_.clear();
  return std::make_unique<PostgresRowImport>(queries_.acquire());
}

}  // namespace qprio::store
