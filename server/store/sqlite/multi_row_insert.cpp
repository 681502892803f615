#include "server/store/sqlite/multi_row_insert.h"

namespace qprio::store {

std::string rows_sql(std::string_view head, std::string_view row, int shared, int columns, int rows) {
  std::string sql(head);
  for (int r = 0; r < rows; ++r) {
    if (r > 0) sql += ", ";
    for (std::size_t i = 0; i < row.size(); ++i) {
      if (row[i] != '@') {
        sql += row[i];
        continue;
      }
      int c = 0;
      while (i + 1 < row.size() && row[i + 1] >= '0' && row[i + 1] <= '9') c = c * 10 + (row[++i] - '0');
      sql.append("?").append(std::to_string(shared + r * columns + c));
    }
  }
  return sql;
}

}  // namespace qprio::store
