// SqliteStore's reads behind the per-test views: each on a pooled reader connection, inside one read
// transaction so a view never mixes two commits.
#include <map>
#include <string>

#include "server/store/flaky_evidence.h"
#include "server/store/sqlite/cycle_row.h"
#include "server/store/sqlite/sqlite_store.h"
#include "server/store/sqlite/transaction.h"
#include "server/store/verdict_text.h"

namespace qprio::store {

namespace {

Blob blob_of(std::span<const std::uint8_t> bytes) { return Blob(bytes.begin(), bytes.end()); }

// The columns read_test_row expects, for tests t LEFT JOIN test_histories f LEFT JOIN cycles c (the
// cycle the test was last seen in, by sequence number: the larger of its tests row's and its history
// row's, schema 7).
constexpr std::string_view kTestRowColumns =
    "t.name, f.history, f.expected_duration, max(t.last_seen_seq, coalesce(f.seen_seq, 0)), c.client_id";
constexpr std::string_view kTestRowJoins =
    "  FROM tests t LEFT JOIN test_histories f ON f.test_id = t.id"
    "  LEFT JOIN cycles c ON c.project_id = t.project_id AND c.seq = max(t.last_seen_seq, coalesce(f.seen_seq, 0))";

TestHistoryRow read_test_row(const Statement& s) {
  TestHistoryRow row;
  row.test = std::string(s.column_text(0));
  if (!s.is_null(1)) row.history = blob_of(s.column_blob(1));
  if (!s.is_null(2)) row.expected_duration = s.column_double(2);
  row.last_seen_seq = static_cast<std::uint64_t>(s.column_int(3));
  if (!s.is_null(4)) row.last_seen_cycle = std::string(s.column_text(4));
  return row;
}

// Reruns that disagreed: the partial index results_flaky holds only these rows. Named, because without
// statistics the planner would walk every result of the window by primary key instead.
void add_rerun_evidence(Connection& reader, std::int64_t project_id, std::int64_t after,
                        std::map<std::int64_t, FlakyTestRow>& by_test) {
  auto s = reader.cached(
      "SELECT r.test_id, c.client_id, c.seq FROM cycles c JOIN results r INDEXED BY results_flaky ON r.cycle_id = c.id"
      " WHERE c.project_id = ?1 AND c.seq > ?2 AND r.flaky = 1");
  s->bind_int(1, project_id).bind_int(2, after);
  while (s->step()) {
    FlakyEvidence e;
    e.cycle = std::string(s->column_text(1));
    e.seq = static_cast<std::uint64_t>(s->column_int(2));
    by_test[s->column_int(0)].evidence.push_back(std::move(e));
  }
}

void add_revision_evidence(Connection& reader, std::int64_t project_id, std::int64_t after,
                           std::map<std::int64_t, FlakyTestRow>& by_test) {
  static const std::string sql = revision_evidence_sql(SqlDialect::sqlite);
  auto s = reader.cached(sql);
  s->bind_int(1, project_id).bind_int(2, after);
  while (s->step()) {
    FlakyEvidence e;
    e.cycle = std::string(s->column_text(1));
    e.seq = static_cast<std::uint64_t>(s->column_int(2));
    if (!s->is_null(3)) e.revision = std::string(s->column_text(3));
    e.other_cycle = std::string(s->column_text(4));
    by_test[s->column_int(0)].evidence.push_back(std::move(e));
  }
}

// Each flaky test's runs in the window: its current count (test_histories.runs) minus the count before
// its first result in the window (results.runs_before, schema 5): one walk of the window's cycles that
// stops at that first result, usually the first cycle. Rows from before schema 5 carry no count; then its
// results in the window are counted one cycle at a time.
void count_runs_and_name(Connection& reader, std::int64_t project_id, std::int64_t after,
                         std::map<std::int64_t, FlakyTestRow>& by_test) {
  static const std::string first_sql = first_runs_in_window_sql(SqlDialect::sqlite);
  static const std::string count_sql = ran_in_window_sql(SqlDialect::sqlite);
  auto first_in_window = reader.cached(first_sql);
  auto count_in_window = reader.cached(count_sql);
  auto name = reader.cached("SELECT name FROM tests WHERE id = ?1");
  for (auto& [test_id, row] : by_test) {
    first_in_window->bind_int(1, project_id).bind_int(2, test_id).bind_int(3, after);
    bool counted = false;
    if (first_in_window->step() && !first_in_window->is_null(0)) {
      const auto before = first_in_window->column_int(0), now = first_in_window->column_int(1);
      row.runs = now > before ? static_cast<std::uint64_t>(now - before) : 0;
      counted = true;
    }
    first_in_window->reset();
    if (!counted) {
      count_in_window->bind_int(1, project_id).bind_int(2, test_id).bind_int(3, after);
      count_in_window->step();
      row.runs = static_cast<std::uint64_t>(count_in_window->column_int(0));
      count_in_window->reset();
    }
    name->bind_int(1, test_id);
    if (name->step()) row.test = std::string(name->column_text(0));
    name->reset();
  }
}

}  // namespace

std::vector<std::optional<std::string>> SqliteStore::cycle_ids(std::string_view project,
                                                         std::span<const std::uint64_t> seqs) const {
  std::vector<std::optional<std::string>> ids(seqs.size());
  if (seqs.empty()) return ids;
  auto reader = readers_.acquire();
  Transaction snapshot(*reader, TransactionMode::deferred);
  const auto project_id = find_project_id(*reader, project);
  if (!project_id) return ids;
  // One lookup per sequence number on the (project_id, seq) index: at most one per distinct cycle named.
  auto s = reader->cached("SELECT client_id FROM cycles WHERE project_id = ?1 AND seq = ?2");
  for (std::size_t i = 0; i < seqs.size(); ++i) {
    s->bind_int(1, *project_id).bind_int(2, static_cast<std::int64_t>(seqs[i]));
    if (s->step()) ids[i] = std::string(s->column_text(0));
    s->reset();
  }
  return ids;
}

std::optional<TestResults> SqliteStore::test_results(std::string_view project, std::string_view test,
                                               std::size_t limit) const {
  auto reader = readers_.acquire();
  Transaction snapshot(*reader, TransactionMode::deferred);
  const auto project_id = find_project_id(*reader, project);
  if (!project_id) return std::nullopt;
  TestResults out;
  std::int64_t test_id = 0;
  {
    static const std::string sql = "SELECT " + std::string(kTestRowColumns) + ", t.id" + std::string(kTestRowJoins) +
                                   " WHERE t.project_id = ?1 AND t.name = ?2";
    auto s = reader->cached(sql);
    s->bind_int(1, *project_id).bind_text(2, test);
    if (!s->step()) return std::nullopt;
    out.test = read_test_row(*s);
    test_id = s->column_int(5);
  }
  // Walks the project's cycles newest first on the (project_id, seq) index and looks each result up by
  // its primary key (cycle_id, test_id): results have no index by test (see schema 002), and this stops
  // after `limit` hits.
  auto s = reader->cached(
      "SELECT * FROM ("
      "  SELECT c.client_id, c.seq, r.verdict, r.duration, r.flaky, r.runs"
      "    FROM cycles c JOIN results r ON r.cycle_id = c.id AND r.test_id = ?2"
      "   WHERE c.project_id = ?1 ORDER BY c.seq DESC LIMIT ?3"
      ") ORDER BY seq ASC");
  s->bind_int(1, *project_id).bind_int(2, test_id).bind_int(3, static_cast<std::int64_t>(limit));
  while (s->step()) {
    TestResultRow r;
    r.cycle = std::string(s->column_text(0));
    r.seq = static_cast<std::uint64_t>(s->column_int(1));
    r.verdict = verdict_from_column(s->column_text(2));
    r.duration = s->column_double(3);
    r.flaky = s->column_int(4) != 0;
    r.runs = static_cast<std::uint32_t>(s->column_int(5));
    out.results.push_back(std::move(r));
  }
  return out;
}

std::optional<std::vector<FlakyTestRow>> SqliteStore::flaky_tests(std::string_view project, std::uint64_t window) const {
  auto reader = readers_.acquire();
  Transaction snapshot(*reader, TransactionMode::deferred);
  const auto project_id = find_project_id(*reader, project);
  if (!project_id) return std::nullopt;
  const std::uint64_t newest = newest_seq(*reader, *project_id);
  const auto after = static_cast<std::int64_t>(newest > window ? newest - window : 0);
  std::map<std::int64_t, FlakyTestRow> by_test;  // test id -> row
  add_rerun_evidence(*reader, *project_id, after, by_test);
  add_revision_evidence(*reader, *project_id, after, by_test);
  if (by_test.empty()) return std::vector<FlakyTestRow>{};
  count_runs_and_name(*reader, *project_id, after, by_test);
  return flaky_rows_by_name(std::move(by_test));
}

}  // namespace qprio::store
