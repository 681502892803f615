// The flaky evidence as GET .../flaky reads it back, the same way on both backends. A test is flaky when
// it both failed and passed on the same code: its reruns disagreed inside one cycle (results.flaky), or two
// cycles of one revision disagree on it (revision_disagreements, written by each commit:
// revision_disagreements.h). Here: the reads both backends run with the same text, and the rows they
// gather put in the answer's order. Pure functions; safe from any thread.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "server/store/sql_dialect.h"
#include "server/store/test_records.h"

namespace qprio::store {

// The reads of GET .../flaky for project ?1 and the cycles after seq ?2 (the window):
// test id, cycle id, seq, revision, other cycle id of each revision disagreement;
std::string revision_evidence_sql(SqlDialect dialect);
// for test ?2 (after seq ?3), the runs_before of its first result in the window and its current runs;
std::string first_runs_in_window_sql(SqlDialect dialect);
// for test ?2 (after seq ?3), its results in the window that ran (rows written before runs_before).
std::string ran_in_window_sql(SqlDialect dialect);

// The flaky rows by test name, each one's evidence oldest first, from the rows gathered by test id.
std::vector<FlakyTestRow> flaky_rows_by_name(std::map<std::int64_t, FlakyTestRow>&& by_test);

}  // namespace qprio::store
