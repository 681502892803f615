#include "core/replay/replay.h"

#include <chrono>
#include <stdexcept>
#include <unordered_set>
#include <vector>

#include "core/replay/baselines.h"
#include "core/util/enum_names.h"
#include "core/util/percentile.h"
#include "core/rl/rng.h"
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
                                                                {Ranker::smith_rule, "smith_rule"}});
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

  std::vector<std::string> names;
  std::vector<tcp::RankedOutcome> outcomes, scratch;
  CycleRecord record;
  for (std::size_t c = 0; c < dataset.cycles.size(); ++c) {
    const Cycle& cycle = dataset.cycles[c];
    for (const tcp::TestResult& r : cycle.results) distinct.insert(r.test);
    const std::vector<tcp::MergedResult> merged = tcp::merge_retries(cycle.results);

    names.clear();
    outcomes.clear();
    for (const tcp::MergedResult& m : merged) {
      if (m.skipped()) continue;
      names.push_back(m.test);
      outcomes.push_back(tcp::RankedOutcome{m.failed(), m.duration});
    }

    record.index = c;
    record.cycle = cycle.id;
    record.rows = cycle.results.size();
    record.merged = merged.size();
    record.tests = names.size();
    record.failures = 0;
    for (const tcp::RankedOutcome& o : outcomes) record.failures += o.failed;

    const auto rank_start = Clock::now();
    const std::vector<std::size_t> agent_order = prioritizer.rank(names);
    record.rank_ms = ms_since(rank_start);

    auto& s = record.scores;
    s[static_cast<std::size_t>(Ranker::agent)] = score_order(outcomes, agent_order, scratch);
    s[static_cast<std::size_t>(Ranker::optimal)] = score_order(outcomes, optimal_order(outcomes), scratch);
    s[static_cast<std::size_t>(Ranker::random)] =
        score_order(outcomes, random_order(outcomes.size(), shuffle), scratch);
    // The history baselines must see the histories as they were before this cycle: score them before learn().
    s[static_cast<std::size_t>(Ranker::last_failure_first)] =
        score_order(outcomes, tcp::last_failure_first_order(names, prioritizer), scratch);
    s[static_cast<std::size_t>(Ranker::shortest_first)] =
        score_order(outcomes, tcp::shortest_first_order(names, prioritizer), scratch);
    s[static_cast<std::size_t>(Ranker::latest_failure)] =
        score_order(outcomes, tcp::latest_failure_order(names, prioritizer), scratch);
    s[static_cast<std::size_t>(Ranker::smith_rule)] =
        score_order(outcomes, tcp::smith_rule_order(names, prioritizer), scratch);

    const auto train_start = Clock::now();
    prioritizer.learn(merged);
    record.train_ms = ms_since(train_start);

    rank_ms.push_back(record.rank_ms);
    train_ms.push_back(record.train_ms);
    for (std::size_t r = 0; r < kRankerCount; ++r) summary.means[r].add(s[r], record.tests);
    ++summary.cycles;
    summary.cycles_with_failures += record.failures > 0;
    summary.rows += record.rows;
    summary.merged_rows += record.merged;
    if (observer) observer(record, dataset.cycles.size());
  }

  summary.tests = distinct.size();
  summary.seconds = std::chrono::duration<double>(Clock::now() - started).count();
  summary.train_ms_per_cycle.median = util::percentile(train_ms, 0.5);
  summary.train_ms_per_cycle.p99 = util::percentile(train_ms, 0.99);
  summary.rank_ms_per_cycle.median = util::percentile(rank_ms, 0.5);
  summary.rank_ms_per_cycle.p99 = util::percentile(rank_ms, 0.99);
  return summary;
}

}  // namespace qprio::replay
