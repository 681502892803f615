#include "core/replay/replay.h"

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <unordered_set>
#include <vector>

#include "core/replay/baselines.h"
#include "core/util/enum_names.h"
#include "core/util/percentile.h"
#include "core/rl/rng.h"
#include "core/tcp/change_rules.h"
#include "core/tcp/history_rules.h"
#include "core/tcp/prioritizer.h"

namespace qprio::replay {

std::string_view to_string(Ranker r) noexcept {
  static constexpr auto kNames = util::make_enum_names<Ranker>({{Ranker::agent, "agent"},
                                                                {Ranker::optimal, "optimal"},
                                                                {Ranker::random, "random"},
                                                                {Ranker::last_failure_first, "last_failure_first"},
                                                                {Ranker::shortest_first, "shortest_first"},
                                                                {Ranker::latest_failure, "latest_failure"},
                                                                {Ranker::smith_rule, "smith_rule"},
                                                                {Ranker::own_file_changed, "own_file_changed"}});
  return kNames.name(r);
}

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// The random baseline draws from its own stream so it never shares numbers with the agent.
std::uint64_t random_baseline_seed(std::uint64_t seed) {
  constexpr std::uint64_t kRandomBaselineStream = 1;
  return rl::derive_seed(seed, kRandomBaselineStream);
}

// Scores `order` (indices into `outcomes`), reusing `scratch` for the reordered outcomes.
tcp::CycleScores score_order(std::span<const tcp::RankedOutcome> outcomes, std::span<const std::size_t> order,
                             std::vector<tcp::RankedOutcome>& scratch) {
  if (order.size() != outcomes.size()) throw std::logic_error("a ranking is not a permutation of the cycle");
  scratch.clear();
  std::vector<bool> seen(outcomes.size(), false);
  for (std::size_t i : order) {
    if (i >= outcomes.size() || seen[i]) throw std::logic_error("a ranking is not a permutation of the cycle");
    seen[i] = true;
    scratch.push_back(outcomes[i]);
  }
  return tcp::score(scratch);
}

}  // namespace

std::optional<RecallAt> recall_at(std::span<const tcp::RankedOutcome> outcomes, std::span<const std::size_t> order) {
  std::size_t failing = 0;
  for (const tcp::RankedOutcome& o : outcomes) failing += o.failed ? 1 : 0;
  if (failing == 0) return std::nullopt;
  std::array<std::size_t, kRecallPoints> limit{};
  for (std::size_t k = 0; k < kRecallCounts.size(); ++k) limit[k] = kRecallCounts[k];
  for (std::size_t k = 0; k < kRecallShares.size(); ++k)
    limit[kRecallCounts.size() + k] =
        static_cast<std::size_t>(std::ceil(kRecallShares[k] * static_cast<double>(outcomes.size()) - 1e-9));
  RecallAt recall{};
  std::array<std::size_t, kRecallPoints> found{};
  for (std::size_t pos = 0; pos < order.size(); ++pos) {
    if (!outcomes[order[pos]].failed) continue;
    for (std::size_t k = 0; k < kRecallPoints; ++k) found[k] += pos < limit[k] ? 1 : 0;
  }
  for (std::size_t k = 0; k < kRecallPoints; ++k) recall[k] = static_cast<double>(found[k]) / static_cast<double>(failing);
  return recall;
}

std::string recall_point_name(std::size_t point) {
  if (point < kRecallCounts.size()) return std::to_string(kRecallCounts[point]);
  return std::to_string(static_cast<int>(std::lround(kRecallShares[point - kRecallCounts.size()] * 100))) + "%";
}

namespace {

// One cycle as the rankers see it: the merged results, the ranked (non-skipped) names and their outcomes.
struct CycleInput {
  std::vector<tcp::MergedResult> merged;
  std::vector<std::string> names;
  std::vector<tcp::RankedOutcome> outcomes;
};

void read_cycle(const Cycle& cycle, std::size_t index, CycleInput& in, CycleRecord& record) {
  in.merged = tcp::merge_retries(cycle.results);
  in.names.clear();
  in.outcomes.clear();
  for (const tcp::MergedResult& m : in.merged) {
    if (m.skipped()) continue;
    in.names.push_back(m.test);
    in.outcomes.push_back(tcp::RankedOutcome{m.failed(), m.duration});
  }
  record.index = index;
  record.cycle = cycle.id;
  record.rows = cycle.results.size();
  record.merged = in.merged.size();
  record.tests = in.names.size();
  record.failures = 0;
  for (const tcp::RankedOutcome& o : in.outcomes) record.failures += o.failed;
}

// Every ranker's order of the cycle, scored into record.scores; the history baselines read the histories
// as they were before this cycle, so this runs before learn(). Adds each order's recall to `recall_sum`.
void score_rankers(const CycleInput& in, const std::vector<std::size_t>& agent_order,
                   std::span<const tcp::TestHistory* const> found, const tcp::ChangeSet& changes,
                   const tcp::Prioritizer& prioritizer, rl::Rng& shuffle, CycleRecord& record,
                   std::array<RecallAt, kRankerCount>& recall_sum) {
  std::vector<tcp::RankedOutcome> scratch;
  std::array<std::vector<std::size_t>, kRankerCount> orders;
  auto scored = [&](Ranker r, std::vector<std::size_t> order) {
    record.scores[static_cast<std::size_t>(r)] = score_order(in.outcomes, order, scratch);
    orders[static_cast<std::size_t>(r)] = std::move(order);
  };
  const auto& names = in.names;
  scored(Ranker::agent, agent_order);
  scored(Ranker::optimal, optimal_order(in.outcomes));
  scored(Ranker::random, random_order(in.outcomes.size(), shuffle));
  scored(Ranker::last_failure_first, tcp::last_failed_then_recent_failures_order(names, prioritizer));
  scored(Ranker::shortest_first, tcp::shortest_first_order(names, prioritizer));
  scored(Ranker::latest_failure, tcp::latest_failure_order(names, found, prioritizer));
  scored(Ranker::smith_rule, tcp::smith_rule_order(names, prioritizer));
  scored(Ranker::own_file_changed, tcp::own_file_changed_order(names, found, changes, prioritizer));
  if (record.failures == 0) return;
  for (std::size_t r = 0; r < kRankerCount; ++r)
    if (const auto at = recall_at(in.outcomes, orders[r]))
      for (std::size_t k = 0; k < kRecallPoints; ++k) recall_sum[r][k] += (*at)[k];
}

void count_cycle(const CycleRecord& record, ReplaySummary& summary) {
  for (std::size_t r = 0; r < kRankerCount; ++r) summary.means[r].add(record.scores[r], record.tests);
  ++summary.cycles;
  summary.cycles_with_failures += record.failures > 0;
  summary.rows += record.rows;
  summary.merged_rows += record.merged;
}

// The means over the cycles, once the loop is done.
void finish_summary(ReplaySummary& summary, const std::array<RecallAt, kRankerCount>& recall_sum,
                    const std::vector<double>& rank_ms, const std::vector<double>& train_ms) {
  if (summary.cycles_with_failures > 0)
    for (std::size_t r = 0; r < kRankerCount; ++r)
      for (std::size_t k = 0; k < kRecallPoints; ++k)
        summary.recall[r][k] = recall_sum[r][k] / static_cast<double>(summary.cycles_with_failures);
  summary.train_ms_per_cycle.median = util::percentile(train_ms, 0.5);
  summary.train_ms_per_cycle.p99 = util::percentile(train_ms, 0.99);
  summary.rank_ms_per_cycle.median = util::percentile(rank_ms, 0.5);
  summary.rank_ms_per_cycle.p99 = util::percentile(rank_ms, 0.99);
}

}  // namespace

ReplaySummary replay(const Dataset& dataset, const ReplayOptions& options, const CycleObserver& observer) {
  tcp::AgentConfig config = options.agent;
  config.seed = options.seed;
  config.validate();
  tcp::Prioritizer prioritizer(config);
  rl::Rng shuffle(random_baseline_seed(options.seed));

  ReplaySummary summary;
  const auto started = Clock::now();
  std::unordered_set<std::string_view> distinct;  // views into `dataset`, which outlives the loop
  std::vector<double> rank_ms, train_ms;
  rank_ms.reserve(dataset.cycles.size());
  train_ms.reserve(dataset.cycles.size());

  CycleInput in;
  CycleRecord record;
  std::array<RecallAt, kRankerCount> recall_sum{};
  for (std::size_t c = 0; c < dataset.cycles.size(); ++c) {
    const Cycle& cycle = dataset.cycles[c];
    for (const tcp::TestResult& r : cycle.results) distinct.insert(r.test);
    read_cycle(cycle, c, in, record);

    const tcp::ChangeSet changes(options.read_changes ? cycle.changed_files : std::vector<std::string>{});
    summary.cycles_with_changes += changes.empty() ? 0 : 1;
    const auto rank_start = Clock::now();
    const std::vector<const tcp::TestHistory*> found = prioritizer.histories_of(in.names);
    const std::vector<std::size_t> agent_order = prioritizer.rank(in.names, found, changes);
    record.rank_ms = ms_since(rank_start);
    score_rankers(in, agent_order, found, changes, prioritizer, shuffle, record, recall_sum);

    const auto train_start = Clock::now();
    prioritizer.learn(in.merged, changes);
    record.train_ms = ms_since(train_start);

    rank_ms.push_back(record.rank_ms);
    train_ms.push_back(record.train_ms);
    count_cycle(record, summary);
    if (observer) observer(record, dataset.cycles.size());
  }
  summary.tests = distinct.size();
  summary.seconds = std::chrono::duration<double>(Clock::now() - started).count();
  finish_summary(summary, recall_sum, rank_ms, train_ms);
  return summary;
}

}  // namespace qprio::replay
