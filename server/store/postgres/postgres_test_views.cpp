// PostgresStore's reads behind the per-test views: cycle ids by sequence number, one test's detail, the
// flaky tests of a window (flaky_evidence.h). Each in one snapshot (pg_snapshot.h), so a view never mixes
// two commits. Thread-safe as PostgresStore.
#include <map>
#include <string>

#include "server/store/flaky_evidence.h"
#include "server/store/postgres/pg_rows.h"
#include "server/store/postgres/pg_snapshot.h"
#include "server/store/postgres/postgres_store.h"
#include "server/store/verdict_text.h"

namespace qprio::store {

using pg::PgConnection;
using pg::PgParams;
using pg::PgResult;

namespace {

// The last-seen cycle: the larger of the tests row's and the history row's (schema 2).
constexpr std::string_view kTestRowColumns =
    "t.name, f.history, f.expected_duration, GREATEST(t.last_seen_seq, COALESCE(f.seen_seq, 0)), c.client_id";
constexpr std::string_view kTestRowJoins =
    "  FROM tests t LEFT JOIN test_histories f ON f.test_id = t.id"
    "  LEFT JOIN cycles c ON c.project_id = t.project_id AND c.seq = GREATEST(t.last_seen_seq, COALESCE(f.seen_seq, 0))";

TestHistoryRow read_test_row(const PgResult& r, int row) {
  TestHistoryRow out;
  out.test = std::string(r.text(row, 0));
  if (!r.is_null(row, 1)) out.history = r.bytes(row, 1);
  if (!r.is_null(row, 2)) out.expected_duration = r.real(row, 2);
  out.last_seen_seq = static_cast<std::uint64_t>(r.integer(row, 3));
  if (!r.is_null(row, 4)) out.last_seen_cycle = std::string(r.text(row, 4));
  return out;
}

std::vector<TestResultRow> read_test_result_rows(const PgResult& r) {
  std::vector<TestResultRow> rows;
  rows.reserve(static_cast<std::size_t>(r.rows()));
  for (int i = 0; i < r.rows(); ++i) {
    TestResultRow row;
    row.cycle = std::string(r.text(i, 0));
    row.seq = static_cast<std::uint64_t>(r.integer(i, 1));
    row.verdict = verdict_from_column(r.text(i, 2));
    row.duration = r.real(i, 3);
    row.flaky = r.integer(i, 4) != 0;
    row.runs = static_cast<std::uint32_t>(r.integer(i, 5));
    rows.push_back(std::move(row));
  }
  return rows;
}

void add_rerun_evidence(PgConnection& c, std::int64_t project_id, std::int64_t after,
                        std::map<std::int64_t, FlakyTestRow>& by_test) {
  const PgResult r = c.exec(
      "SELECT r.test_id, c.client_id, c.seq FROM cycles c JOIN results r ON r.cycle_id = c.id"
      " WHERE c.project_id = $1 AND c.seq > $2 AND r.flaky = 1",
      PgParams().integer(project_id).integer(after), "reading flaky results");
  for (int i = 0; i < r.rows(); ++i) {
    FlakyEvidence e;
    e.cycle = std::string(r.text(i, 1));
    e.seq = static_cast<std::uint64_t>(r.integer(i, 2));
    by_test[r.integer(i, 0)].evidence.push_back(std::move(e));
  }
}

void add_revision_evidence(PgConnection& c, std::int64_t project_id, std::int64_t after,
                           std::map<std::int64_t, FlakyTestRow>& by_test) {
  static const std::string sql = revision_evidence_sql(SqlDialect::postgres);
  const PgResult r = c.exec(sql, PgParams().integer(project_id).integer(after), "reading revision disagreements");
  for (int i = 0; i < r.rows(); ++i) {
    FlakyEvidence e;
    e.cycle = std::string(r.text(i, 1));
    e.seq = static_cast<std::uint64_t>(r.integer(i, 2));
    if (!r.is_null(i, 3)) e.revision = std::string(r.text(i, 3));
    e.other_cycle = std::string(r.text(i, 4));
    by_test[r.integer(i, 0)].evidence.push_back(std::move(e));
  }
}

// As in SQLite (sqlite_test_views.cpp): the current count minus the count before the first result in the
// window, else (rows without runs_before) the results in the window counted.
void count_runs_and_name(PgConnection& c, std::int64_t project_id, std::int64_t after,
                         std::map<std::int64_t, FlakyTestRow>& by_test) {
  static const std::string first_sql = first_runs_in_window_sql(SqlDialect::postgres);
  static const std::string count_sql = ran_in_window_sql(SqlDialect::postgres);
  for (auto& [test_id, row] : by_test) {
    const PgParams params = PgParams().integer(project_id).integer(test_id).integer(after);
    const PgResult first = c.exec(first_sql, params, "reading a flaky test's runs");
    if (first.rows() > 0 && !first.is_null(0, 0)) {
      const auto before = first.integer(0, 0), now = first.integer(0, 1);
      row.runs = now > before ? static_cast<std::uint64_t>(now - before) : 0;
    } else {
      row.runs = static_cast<std::uint64_t>(c.exec(count_sql, params, "counting a flaky test's runs").integer(0, 0));
    }
    const PgResult name = c.exec("SELECT name FROM tests WHERE id = $1", PgParams().integer(test_id), "naming a test");
    if (name.rows() > 0) row.test = std::string(name.text(0, 0));
  }
}

}  // namespace

std::vector<std::optional<std::string>> PostgresStore::cycle_ids(std::string_view project,
                                                                 std::span<const std::uint64_t> seqs) const {
  std::vector<std::optional<std::string>> ids(seqs.size());
  if (seqs.empty()) return ids;
  return pg::in_snapshot(queries_, [&](PgConnection& c) {
    const auto project_id = pg::find_project_id(c, project);
    if (!project_id) return ids;
    // One statement for all of them: an array of the sequence numbers, looked up on (project_id, seq).
    pg::ArrayLiteral array;
    for (const std::uint64_t seq : seqs) array.integer(static_cast<std::int64_t>(seq));
    const PgResult r = c.exec("SELECT seq, client_id FROM cycles WHERE project_id = $1 AND seq = ANY($2::bigint[])",
                              PgParams().integer(*project_id).text(array.str()), "reading cycle ids");
    std::map<std::uint64_t, std::string> by_seq;
    for (int i = 0; i < r.rows(); ++i) by_seq.emplace(static_cast<std::uint64_t>(r.integer(i, 0)), std::string(r.text(i, 1)));
    for (std::size_t i = 0; i < seqs.size(); ++i) {
      if (const auto it = by_seq.find(seqs[i]); it != by_seq.end()) ids[i] = it->second;
    }
    return ids;
  });
}

std::optional<TestResults> PostgresStore::test_results(std::string_view project, std::string_view test,
                                                       std::size_t limit) const {
  static const std::string test_sql = "SELECT " + std::string(kTestRowColumns) + ", t.id" + std::string(kTestRowJoins) +
                                      " WHERE t.project_id = $1 AND t.name = $2";
  return pg::read_project(queries_, project, [&](PgConnection& c, std::int64_t project_id) -> std::optional<TestResults> {
    TestResults out;
    std::int64_t test_id = 0;
    {
      const PgResult r = c.exec(test_sql, PgParams().integer(project_id).text(test), "reading the test");
      if (r.rows() == 0) return std::nullopt;
      out.test = read_test_row(r, 0);
      test_id = r.integer(0, 5);
    }
    const PgResult r = c.exec(
        "SELECT * FROM ("
        "  SELECT c.client_id, c.seq, r.verdict, r.duration, r.flaky, r.runs"
        "    FROM cycles c JOIN results r ON r.cycle_id = c.id AND r.test_id = $2"
        "   WHERE c.project_id = $1 ORDER BY c.seq DESC LIMIT $3"
        ") newest ORDER BY seq ASC",
        PgParams().integer(project_id).integer(test_id).integer(static_cast<std::int64_t>(limit)),
        "reading the test's results");
    out.results = read_test_result_rows(r);
    return out;
  });
}

std::optional<std::vector<FlakyTestRow>> PostgresStore::flaky_tests(std::string_view project,
                                                                    std::uint64_t window) const {
  return pg::read_project(queries_, project, [&](PgConnection& c, std::int64_t project_id) {
    const std::uint64_t newest = pg::newest_seq(c, project_id);
    const auto after = static_cast<std::int64_t>(newest > window ? newest - window : 0);
    std::map<std::int64_t, FlakyTestRow> by_test;  // test id -> row
    add_rerun_evidence(c, project_id, after, by_test);
    add_revision_evidence(c, project_id, after, by_test);
    if (!by_test.empty()) count_runs_and_name(c, project_id, after, by_test);
    return std::optional<std::vector<FlakyTestRow>>(flaky_rows_by_name(std::move(by_test)));
  });
}

}  // namespace qprio::store
