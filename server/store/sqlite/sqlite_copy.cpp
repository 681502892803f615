// SqliteStore's side of copying a database: every table read in one snapshot, and an import that
// writes rows with their ids in one transaction under the writer mutex.
#include <mutex>
#include <string>

#include "server/store/sqlite/sqlite_store.h"
#include "server/store/sqlite/transaction.h"

namespace qprio::store {

namespace {

std::string select_sql(const TableSpec& table) {
  std::string sql = "SELECT ";
  for (std::size_t i = 0; i < table.columns.size(); ++i) {
    if (i) sql += ", ";
    sql += table.columns[i].name;
  }
  sql += " FROM ";
  sql += table.name;
  sql += " ORDER BY ";
  sql += table.order_by;
  return sql;
}

std::string insert_sql(const TableSpec& table) {
  std::string sql = "INSERT INTO ";
  sql += table.name;
  sql += " (";
  std::string values;
  for (std::size_t i = 0; i < table.columns.size(); ++i) {
    if (i) {
      sql += ", ";
      values += ", ";
    }
    sql += table.columns[i].name;
    values += '?';
    values += std::to_string(i + 1);
  }
  sql += ") VALUES (";
  sql += values;
  sql += ')';
  return sql;
}

class SqliteRowImport final : public RowImport {
 public:
  SqliteRowImport(std::mutex& writer_mutex, Connection& writer)
      : lock_(writer_mutex), writer_(writer), transaction_(writer) {
    auto s = writer_.cached("SELECT count(*) FROM projects");
    s->step();
    if (s->column_int(0) > 0) {
      throw StoreError(StoreErrorKind::invalid_argument, "the destination database already holds projects; copy into an empty one");
    }
  }

  void row(const TableSpec& table, Row row) override {
    auto s = writer_.cached(insert_sql(table));
    for (std::size_t i = 0; i < row.size(); ++i) {
      const int index = static_cast<int>(i + 1);
      const Value& v = row[i];
      if (std::holds_alternative<std::monostate>(v)) {
        s->bind_null(index);
      } else if (const auto* n = std::get_if<std::int64_t>(&v)) {
        s->bind_int(index, *n);
      } else if (const auto* d = std::get_if<double>(&v)) {
        s->bind_double(index, *d);
      } else if (const auto* t = std::get_if<std::string>(&v)) {
        s->bind_text(index, *t);
      } else {
        s->bind_blob(index, std::get<Blob>(v));
      }
    }
    s->run();
  }

  void commit() override { transaction_.commit(); }

 private:
  std::unique_lock<std::mutex> lock_;
  Connection& writer_;
  Transaction transaction_;
};

}  // namespace

void SqliteStore::export_rows(RowSink& sink) const {
  auto reader = readers_.acquire();
  Transaction snapshot(*reader, TransactionMode::deferred);
  for (const TableSpec& table : copied_tables()) {
    Statement s = reader->prepare(select_sql(table));
    while (s.step()) {
      Row row;
      row.reserve(table.columns.size());
      for (std::size_t i = 0; i < table.columns.size(); ++i) {
        const int column = static_cast<int>(i);
        if (s.is_null(column)) {
          row.emplace_back(std::monostate{});
          continue;
        }
        switch (table.columns[i].type) {
          case ColumnType::integer:
          case ColumnType::boolean: row.emplace_back(s.column_int(column)); break;
          case ColumnType::real: row.emplace_back(s.column_double(column)); break;
          case ColumnType::text: row.emplace_back(std::string(s.column_text(column))); break;
          case ColumnType::blob: {
            const auto bytes = s.column_blob(column);
            row.emplace_back(Blob(bytes.begin(), bytes.end()));
            break;
          }
        }
      }
      sink.row(table, std::move(row));
    }
  }
}

std::unique_ptr<RowImport> SqliteStore::import_rows() {
  // Imported rows bring their own ids: nothing cached before may describe them.
  test_ids_.clear();
  return std::make_unique<SqliteRowImport>(writer_mutex_, writer_);
}

}  // namespace qprio::store
