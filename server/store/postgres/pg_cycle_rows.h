// The statements that write one cycle's rows on PostgreSQL: the second round trip of
// PostgresStore::commit_cycle, a handful of statements whatever the cycle's size, ending with COMMIT; for
// a cycle of a revision, ending with the read of the revision's earlier results instead, and a third
// round trip writes what the rule found in them (revision_disagreements.h) and commits.
// Results and histories travel as one typed array per column (unnest), not one round trip per row:
// parsing typed arrays costs the server a fraction of what the same rows as JSON cost. Later statements
// find the new cycle row by (project_id, seq), so none needs an earlier one's answer on this side.
// Pure builders; safe from any thread (they only read their arguments).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "server/store/cycle_commit.h"
#include "server/store/cycle_test_ids.h"
#include "server/store/postgres/pg_connection.h"
#include "server/store/records.h"
#include "server/store/revision_disagreements.h"

namespace qprio::store::pg {

// What every row of one commit is written under: the project, the new cycle's number, the time.
struct PgCycleKey {
  std::int64_t project_id = 0;
  std::int64_t seq = 0;
  std::int64_t now = 0;
};

struct PgCycleStatements {
  std::vector<PgStatement> statements;  // the last one is COMMIT, or the read of earlier_results
  // The statement writing the results of tests with cached ids; empty when there are none.
  std::optional<std::size_t> results_by_id;
  // The statement writing the results of the other tests by name: it creates the new tests and answers
  // (id, name) of every test it resolved. Empty when every result's id was cached.
  std::optional<std::size_t> results_by_name;
  // For a cycle of a revision: the statement reading the earlier cycles' results (cycle id, seq, test id,
  // verdict); the transaction is still open after it.
  std::optional<std::size_t> earlier_results;
};

// The statements for `cycle`, given its ids as far as the cache knew them (CycleTestIds after
// assign_histories) and every history's blob in one buffer (`history_blobs`, in the histories' order):
// one binary bytea the statements slice by offsets instead of an array of hex texts twice the size.
PgCycleStatements cycle_statements(const NewCycle& cycle, const CycleColumns& columns, const CycleTestIds& ids,
                                   std::span<const std::uint8_t> history_blobs, const PgCycleKey& key);

// The rule on the earlier cycles' results as read (`earlier`), for the new cycle's results with their ids
// (every id known: the cached ones and those the results' statement answered).
RevisionDisagreements decide_revision_disagreements(const NewCycle& cycle, const CycleTestIds& ids,
                                                    const PgResult& earlier);
// The third round trip of a cycle of a revision: the disagreements found (if any) and COMMIT.
std::vector<PgStatement> revision_statements(const std::vector<RevisionDisagreement>& found, const PgCycleKey& key);

// Every history's blob of `cycle`, one after the other.
Blob concatenated_histories(const NewCycle& cycle);

}  // namespace qprio::store::pg
