#include "server/store/sql_dialect.h"

namespace qprio::store {

std::string in_dialect(std::string_view sql, SqlDialect dialect) {
  std::string out(sql);
  if (dialect == SqlDialect::postgres) {
    for (char& c : out) {
      if (c == '?') c = '$';
    }
  }
  return out;
}

std::string_view by_name_order(SqlDialect dialect) noexcept {
  return dialect == SqlDialect::postgres ? " COLLATE \"C\"" : "";
}

}  // namespace qprio::store
