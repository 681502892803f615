// RevisionDisagreements: the rule that makes two cycles of one revision evidence of a flaky test, decided
// in C++ on rows each backend reads inside a cycle's commit. For each test of the new cycle that passed
// where an earlier cycle of the same revision failed it, or the other way round (a skip is neither; a
// failure is tcp::is_failure's), one row of revision_disagreements (schema 5 / PostgreSQL 1) names the
// newest such cycle among the newest kRevisionCyclesCompared earlier ones; GET .../flaky reads them.
// Not thread-safe: one commit's, on the committing thread.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "core/tcp/result.h"
#include "server/store/records.h"
#include "server/store/sql_dialect.h"

namespace qprio::store {

// Reruns of one commit are a handful; the bound keeps a revision posted thousands of times from making
// each of its commits read thousands of cycles.
inline constexpr int kRevisionCyclesCompared = 20;

// The earlier cycles a commit compares: id and seq of project ?1's newest ?4 cycles of revision ?3 other
// than the new one (seq ?2), newest first.
std::string earlier_cycles_of_revision_sql(SqlDialect dialect);

// One disagreement found: the new cycle's test and the earlier cycle (its row id) it disagrees with.
struct RevisionDisagreement {
  std::int64_t test_id = 0;
  std::int64_t other_cycle_id = 0;
  friend bool operator==(const RevisionDisagreement&, const RevisionDisagreement&) = default;
};

class RevisionDisagreements {
 public:
  // The new cycle's results, by the test ids they are written with (`test_ids[k]` for result k; a 0 is a
  // test that cannot have run before, and is left out).
  RevisionDisagreements(const NewCycle& cycle, std::span<const std::int64_t> test_ids);

  // One result of an earlier cycle of the revision (cycle `cycle_id`, number `seq`), in any order.
  void ran_before(std::int64_t test_id, tcp::Verdict verdict, std::uint64_t seq, std::int64_t cycle_id);

  // Every test that disagrees with an earlier cycle, with the newest such cycle; by test id.
  std::vector<RevisionDisagreement> found() const;

 private:
  struct Now {
    bool failed = false;
    std::uint64_t other_seq = 0;  // the newest disagreeing cycle so far (0: none)
    std::int64_t other_cycle_id = 0;
  };
  std::unordered_map<std::int64_t, Now> now_;  // the tests that ran (not skipped) in the new cycle
};

}  // namespace qprio::store
