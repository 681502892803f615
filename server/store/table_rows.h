// The store's tables as plain rows, for copying a whole database from one backend to another
// (qpriod copy): the one list of tables and columns both schemas share (same names, same meaning),
// in an order where every row's references come before it, and the typed values of one row.
// Immutable tables and plain values; safe to read from any thread.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "server/store/records.h"

namespace qprio::store {

// boolean: an INTEGER 0/1 in SQLite, a BOOLEAN in PostgreSQL; held as the integer 0 or 1.
enum class ColumnType { integer, real, text, blob, boolean };

struct ColumnSpec {
  std::string_view name;
  ColumnType type;
};

struct TableSpec {
  std::string_view name;
  std::vector<ColumnSpec> columns;
  std::string_view order_by;  // a total order, so two copies list their rows alike
};

// Every table of the schema (SQLite version 12, PostgreSQL version 7), parents first.
const std::vector<TableSpec>& copied_tables();

// NULL, or the value in its column's type.
using Value = std::variant<std::monostate, std::int64_t, double, std::string, Blob>;
using Row = std::vector<Value>;

// Where export_rows hands the rows: every table of copied_tables() in order, each row in its
// table's order_by.
class RowSink {
 public:
  virtual ~RowSink() = default;
  virtual void row(const TableSpec& table, Row row) = 0;
};

// Writes rows into an empty database in one transaction: nothing is visible (or left behind on
// failure) until commit().
class RowImport : public RowSink {
 public:
  virtual void commit() = 0;
};

}  // namespace qprio::store
