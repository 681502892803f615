#include "core/replay/subset_replay.h"

#include <algorithm>
#include <deque>
#include <stdexcept>
#include <string_view>
#include <unordered_map>
#include <utility>

#include "core/replay/baselines.h"
#include "core/rl/rng.h"
#include "core/tcp/change_rules.h"
#include "core/tcp/history_rules.h"
#include "core/tcp/prioritizer.h"

namespace qprio::replay {

void SubsetOptions::validate() const {
  if (!(value > 0.0 && value <= 1.0))
    throw std::invalid_argument(mode == SubsetMode::share ? "the subset share must be in (0, 1]"
                                                          : "the confidence target must be in (0, 1]");
  if (full_every > 100000) throw std::invalid_argument("full_every must be in 0..100000");
  if (confidence_cycles < tcp::kMinConfidenceCycles || confidence_cycles > 1000)
    throw std::invalid_argument("confidence_cycles must be in 10..1000");
}

bool is_full_run(std::size_t index, std::size_t full_every) noexcept {
  return full_every > 0 && (index + 1) % full_every == 0;
}

std::optional<double> SubsetRankerSummary::caught() const {
  if (failing_cycles == 0) return std::nullopt;
  return static_cast<double>(caught_cycles) / static_cast<double>(failing_cycles);
}

std::optional<double> SubsetRankerSummary::cycles_to_find() const {
  if (found_later == 0) return std::nullopt;
  return cycles_to_find_sum / static_cast<double>(found_later);
}

std::optional<double> SubsetRankerSummary::time_saved() const {
  if (!(actual_seconds > 0.0)) return std::nullopt;
  return unselected_seconds / actual_seconds;
}

std::optional<double> SubsetRankerSummary::expected_share() const {
  if (!(expected_seconds > 0.0)) return std::nullopt;
  return selected_expected_seconds / expected_seconds;
}

std::optional<double> SubsetRankerSummary::confidence_share() const {
  if (confidence_share_cycles == 0) return std::nullopt;
  return confidence_share_sum / static_cast<double>(confidence_share_cycles);
}

std::optional<double> SubsetRankerSummary::min_full_window() const {
  std::optional<double> low;
  for (const SubsetWindow& w : windows) {
    if (w.failing_cycles < kSubsetWindowCycles) continue;
    const double share = static_cast<double>(w.caught) / static_cast<double>(w.failing_cycles);
    if (!low || share < *low) low = share;
  }
  return low;
}

namespace {

// One cycle as every ranker sees it: the ranked (non-skipped) tests with their ground truth.
struct CycleView {
  std::vector<tcp::MergedResult> merged;
  std::vector<std::string> names;                // ranked tests
  std::vector<std::size_t> merged_index;         // names[i] is merged[merged_index[i]]
  std::vector<tcp::RankedOutcome> outcomes;      // by index into names: verdict and actual duration
  bool failing = false;
};

CycleView view_of(const Cycle& cycle) {
  CycleView v;
  v.merged = tcp::merge_retries(cycle.results);
  for (std::size_t m = 0; m < v.merged.size(); ++m) {
    if (v.merged[m].skipped()) continue;
    v.names.push_back(v.merged[m].test);
    v.merged_index.push_back(m);
    v.outcomes.push_back(tcp::RankedOutcome{v.merged[m].failed(), v.merged[m].duration});
    v.failing = v.failing || v.merged[m].failed();
  }
  return v;
}

// One ranker's loop: its own histories (fed only what its subsets ran), its pending missed failures and the
// first-failure shares of the failing cycles it has seen run everything.
struct Lane {
  Ranker ranker;
  tcp::Prioritizer prioritizer;
  rl::Rng rng;
  std::deque<double> shares;  // newest last, at most confidence_cycles
  std::unordered_map<std::string, std::vector<std::size_t>> pending;  // test -> cycles it failed unselected
  SubsetRankerSummary summary;
};

tcp::AgentConfig lane_config(Ranker r, const ReplayOptions& options) {
  tcp::AgentConfig config = options.agent;
  config.seed = options.seed;
  if (r != Ranker::agent) {
    // A baseline reads only the histories; its agent is never asked, so it trains as little as allowed.
    config.max_pairs = 1;
    config.choose_rule = false;
  }
  return config;
}

// The same stream as the full replay's random baseline (replay.cpp), so both draw the same first order.
std::uint64_t random_seed(std::uint64_t seed) { return rl::derive_seed(seed, 1); }

// `objective`: what the order is for (a subset is cut from it, or it runs whole), as the daemon ranks it.
std::vector<std::size_t> order_of(Lane& lane, const CycleView& v, std::span<const tcp::TestHistory* const> found,
                                  const tcp::ChangeSet& changes, tcp::RankObjective objective) {
  const tcp::Prioritizer& p = lane.prioritizer;
  switch (lane.ranker) {
    case Ranker::agent: return p.rank(v.names, found, changes, objective);
    case Ranker::optimal: return optimal_order(v.outcomes);
    case Ranker::random: return random_order(v.names.size(), lane.rng);
    case Ranker::last_failure_first: return tcp::last_failed_then_recent_failures_order(v.names, p);
    case Ranker::shortest_first: return tcp::shortest_first_order(v.names, p);
    case Ranker::latest_failure: return tcp::latest_failure_order(v.names, found, p);
    case Ranker::smith_rule: return tcp::smith_rule_order(v.names, p);
    case Ranker::own_file_changed: return tcp::own_file_changed_order(v.names, found, changes, p);
  }
  throw std::logic_error("unknown ranker");
}

// The share this cycle runs (none: everything), chosen only from what earlier cycles showed.
std::optional<double> target_share(Lane& lane, const SubsetOptions& o, bool full_run) {
  if (full_run) {
    ++lane.summary.full_runs;
    return std::nullopt;
  }
  if (o.mode == SubsetMode::share) return o.value;
  if (lane.shares.size() < tcp::kMinConfidenceCycles) {
    ++lane.summary.everything_runs;
    return std::nullopt;
  }
  const std::vector<double> seen(lane.shares.begin(), lane.shares.end());
  const double share = tcp::share_for_confidence(seen, o.value);
  lane.summary.confidence_share_sum += share;
  ++lane.summary.confidence_share_cycles;
  return share;
}

// Marks the selected tests (by index into names); `expected` is by position in `order`.
std::vector<bool> select(std::span<const std::size_t> order, std::span<const double> expected,
                         const std::optional<double>& share, SubsetRankerSummary& s) {
  std::vector<bool> selected(order.size(), share ? false : true);
  if (!share) return selected;
  double total = 0.0;
  for (double e : expected) total += e;
  const tcp::Selection pick = tcp::fill_time_budget(expected, *share * total);
  s.forced_first += pick.forced_first ? 1 : 0;
  for (std::size_t pos : pick.positions) selected[order[pos]] = true;
  return selected;
}

// The confidence window's share of a cycle (not tcp::first_failure_share, which reads actual seconds): the
// share of the cycle's expected time up to and including the first failing test that ran, in the order
// the cycle was given (the selected tests in priority order): what a daemon knows of the cycle afterwards.
// Any budget of at least that share runs the test. When that test heads the order and no test is expected
// shorter, every budget runs it (it fits, or nothing fits and the never-empty rule takes it): share 0. A
// cycle of one test is the common case; counting it at share 1 would make a confidence target run everything.
std::optional<double> window_share(std::span<const std::size_t> order, std::span<const double> expected,
                                   const std::vector<bool>& selected, const CycleView& v) {
  double total = 0.0;
  for (double e : expected) total += e;
  double spent = 0.0;
  for (std::size_t pos = 0; pos < order.size(); ++pos) {
    const std::size_t i = order[pos];
    if (!selected[i]) continue;
    spent += expected[pos];
    if (!v.outcomes[i].failed) continue;
    if (pos == 0 && expected[0] <= *std::min_element(expected.begin(), expected.end())) return 0.0;
    return total > 0.0 ? std::min(1.0, spent / total) : 0.0;
  }
  return std::nullopt;
}

// Counts what the selection caught, missed and found later, and its time.
void tally(Lane& lane, std::size_t c, const CycleView& v, const std::vector<bool>& selected) {
  SubsetRankerSummary& s = lane.summary;
  bool caught = false;
  for (std::size_t i = 0; i < v.names.size(); ++i) {
    s.actual_seconds += v.outcomes[i].duration;
    s.selected_tests += selected[i] ? 1 : 0;
    if (!selected[i]) s.unselected_seconds += v.outcomes[i].duration;
    if (!v.outcomes[i].failed) continue;
    if (!selected[i]) {
      ++s.missed_failures;
      lane.pending[v.names[i]].push_back(c);
      continue;
    }
    caught = true;
    const auto it = lane.pending.find(v.names[i]);
    if (it == lane.pending.end()) continue;
    for (std::size_t missed_at : it->second) {
      ++s.found_later;
      s.cycles_to_find_sum += static_cast<double>(c - missed_at);
    }
    lane.pending.erase(it);
  }
  s.ranked_tests += v.names.size();
  if (!v.failing) return;
  const std::size_t window = s.failing_cycles / kSubsetWindowCycles;
  if (s.windows.size() <= window) s.windows.emplace_back();
  ++s.windows[window].failing_cycles;
  ++s.failing_cycles;
  if (caught) {
    ++s.caught_cycles;
    ++s.windows[window].caught;
  }
}

// The cycle as the lane's daemon receives it: every result on a full selection (skipped records too, as the
// full replay learns them), else only the selected tests' results: an unselected test records nothing.
std::vector<tcp::MergedResult> ran(const CycleView& v, const std::vector<bool>& selected) {
  bool all = true;
  for (bool s : selected) all = all && s;
  if (all) return v.merged;
  std::vector<tcp::MergedResult> out;
  for (std::size_t i = 0; i < v.names.size(); ++i)
    if (selected[i]) out.push_back(v.merged[v.merged_index[i]]);
  return out;
}

void step(Lane& lane, std::size_t c, const CycleView& v, const tcp::ChangeSet& changes, const SubsetOptions& o,
          const SubsetObserver& observer) {
  const std::vector<const tcp::TestHistory*> found = lane.prioritizer.histories_of(v.names);
  // The share is chosen before the order (from earlier cycles only), so the order knows what it is for.
  const bool full_run = is_full_run(c, o.full_every);
  const std::optional<double> share = target_share(lane, o, full_run);
  const std::vector<std::size_t> order = order_of(lane, v, found, changes, tcp::objective_of_share(share));
  std::vector<double> expected(order.size());  // by position in order, from what the lane's histories know
  for (std::size_t pos = 0; pos < order.size(); ++pos)
    expected[pos] = lane.prioritizer.expected_duration(found[order[pos]]);
  const std::vector<bool> selected = select(order, expected, share, lane.summary);
  tally(lane, c, v, selected);
  for (std::size_t pos = 0; pos < order.size(); ++pos) {
    lane.summary.expected_seconds += expected[pos];
    if (selected[order[pos]]) lane.summary.selected_expected_seconds += expected[pos];
  }
  // Only a cycle that ran everything shows where its first failure falls in the whole order: a subset
  // cycle whose subset missed its failure is never seen failing, so its share would truncate the sample at
  // the chosen share and the target would drift down cycle after cycle.
  const bool ran_everything = std::all_of(selected.begin(), selected.end(), [](bool s) { return s; });
  if (const auto first = ran_everything ? window_share(order, expected, selected, v) : std::nullopt) {
    lane.shares.push_back(*first);
    if (lane.shares.size() > o.confidence_cycles) lane.shares.pop_front();
  }
  if (observer) {
    std::vector<double> by_test(order.size());
    for (std::size_t pos = 0; pos < order.size(); ++pos) by_test[order[pos]] = expected[pos];
    observer(SubsetCycle{c, lane.ranker, v.names, order, selected, by_test, full_run, share});
  }
  lane.prioritizer.learn(ran(v, selected), changes);
}

}  // namespace

SubsetSummary replay_subsets(const Dataset& dataset, const ReplayOptions& options, const SubsetOptions& subset,
                             std::span<const Ranker> rankers, const SubsetObserver& observer) {
  subset.validate();
  std::vector<Lane> lanes;
  lanes.reserve(rankers.size());
  for (Ranker r : rankers) {
    const tcp::AgentConfig config = lane_config(r, options);
    config.validate();
    lanes.push_back(Lane{r, tcp::Prioritizer(config), rl::Rng(random_seed(options.seed)), {}, {}, {}});
  }
  for (std::size_t c = 0; c < dataset.cycles.size(); ++c) {
    const Cycle& cycle = dataset.cycles[c];
    const CycleView view = view_of(cycle);
    const tcp::ChangeSet changes(options.read_changes ? cycle.changed_files : std::vector<std::string>{});
    for (Lane& lane : lanes) step(lane, c, view, changes, subset, observer);
  }
  SubsetSummary out;
  out.options = subset;
  for (Lane& lane : lanes) {
    for (const auto& [test, cycles] : lane.pending) lane.summary.never_found += cycles.size();
    out.rankers[static_cast<std::size_t>(lane.ranker)] = std::move(lane.summary);
  }
  return out;
}

}  // namespace qprio::replay
