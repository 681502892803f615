#include "server/store/flaky_evidence.h"

#include <algorithm>

#include "core/tcp/result.h"
#include "server/store/verdict_text.h"

namespace qprio::store {

namespace {

// 'text', as an SQL string literal of a stored spelling (none holds a quote).
std::string quoted(std::string_view text) {
  std::string literal(1, '\'');
  literal.append(text).push_back('\'');
  return literal;
}

}  // namespace

std::string revision_evidence_sql(SqlDialect dialect) {
  return in_dialect(
      "SELECT d.test_id, c.client_id, c.seq, c.revision, o.client_id"
      "  FROM cycles c JOIN revision_disagreements d ON d.cycle_id = c.id JOIN cycles o ON o.id = d.other_cycle_id"
      " WHERE c.project_id = ?1 AND c.seq > ?2",
      dialect);
}

std::string first_runs_in_window_sql(SqlDialect dialect) {
  return in_dialect(
      "SELECT r.runs_before, f.runs FROM cycles c JOIN results r ON r.cycle_id = c.id AND r.test_id = ?2"
      "  JOIN test_histories f ON f.test_id = ?2"
      " WHERE c.project_id = ?1 AND c.seq > ?3 ORDER BY c.seq LIMIT 1",
      dialect);
}

std::string ran_in_window_sql(SqlDialect dialect) {
  std::string sql =
      "SELECT count(*) FROM cycles c JOIN results r ON r.cycle_id = c.id AND r.test_id = ?2"
      " WHERE c.project_id = ?1 AND c.seq > ?3 AND r.verdict <> ";
  sql.append(quoted(verdict_column(tcp::Verdict::skipped)));
  return in_dialect(sql, dialect);
}

std::vector<FlakyTestRow> flaky_rows_by_name(std::map<std::int64_t, FlakyTestRow>&& by_test) {
  std::vector<FlakyTestRow> rows;
  rows.reserve(by_test.size());
  for (auto& [test_id, row] : by_test) {
    std::stable_sort(row.evidence.begin(), row.evidence.end(),
                     [](const FlakyEvidence& a, const FlakyEvidence& b) { return a.seq < b.seq; });
    rows.push_back(std::move(row));
  }
  std::sort(rows.begin(), rows.end(), [](const FlakyTestRow& a, const FlakyTestRow& b) { return a.test < b.test; });
  return rows;
}

}  // namespace qprio::store
