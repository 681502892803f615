#include "server/store/revision_disagreements.h"

#include <algorithm>

namespace qprio::store {

std::string earlier_cycles_of_revision_sql(SqlDialect dialect) {
  return in_dialect(
      "SELECT id, seq FROM cycles WHERE project_id = ?1 AND revision = ?3 AND seq <> ?2 ORDER BY seq DESC LIMIT ?4",
      dialect);
}

RevisionDisagreements::RevisionDisagreements(const NewCycle& cycle, std::span<const std::int64_t> test_ids) {
  now_.reserve(cycle.results.size());
  for (std::size_t k = 0; k < cycle.results.size(); ++k) {
    const tcp::Verdict verdict = cycle.results[k].verdict;
    if (verdict == tcp::Verdict::skipped || test_ids[k] == 0) continue;
    now_.emplace(test_ids[k], Now{tcp::is_failure(verdict), 0, 0});
  }
}

void RevisionDisagreements::ran_before(std::int64_t test_id, tcp::Verdict verdict, std::uint64_t seq,
                                       std::int64_t cycle_id) {
  if (verdict == tcp::Verdict::skipped) return;
  const auto it = now_.find(test_id);
  if (it == now_.end() || tcp::is_failure(verdict) == it->second.failed || seq <= it->second.other_seq) return;
  it->second.other_seq = seq;
  it->second.other_cycle_id = cycle_id;
}

std::vector<RevisionDisagreement> RevisionDisagreements::found() const {
  std::vector<RevisionDisagreement> rows;
  for (const auto& [test_id, now] : now_) {
    if (now.other_seq != 0) rows.push_back({test_id, now.other_cycle_id});
  }
  std::sort(rows.begin(), rows.end(),
            [](const RevisionDisagreement& a, const RevisionDisagreement& b) { return a.test_id < b.test_id; });
  return rows;
}

}  // namespace qprio::store
