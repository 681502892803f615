#include "server/service/cycle_evaluation.h"

#include <algorithm>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "core/tcp/history_rules.h"
#include "core/tcp/metrics.h"

namespace qprio::server {

namespace {

store::OrderScores score_order(const std::vector<std::size_t>& order,
                               const std::vector<const tcp::MergedResult*>& result_of) {
  std::vector<tcp::RankedOutcome> ranked;
  ranked.reserve(order.size());
  for (std::size_t i : order) ranked.push_back({tcp::is_failure(result_of[i]->verdict), result_of[i]->duration});
  const auto scores = tcp::score(ranked);
  return {scores.apfd, scores.apfdc, scores.nrpa, tcp::first_failure_seconds(ranked)};
}

// The share of the cycle's test time spent up to and including each failing test of `order`, in the
// order they are found. A cycle whose tests all took 0 s counts positions instead of seconds.
std::vector<double> detection_shares(const std::vector<std::size_t>& order,
                                     const std::vector<const tcp::MergedResult*>& result_of, double total) {
  std::vector<double> shares;
  double spent = 0.0;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const tcp::MergedResult& r = *result_of[order[k]];
    spent += r.duration;
    if (!tcp::is_failure(r.verdict)) continue;
    const double share = total > 0.0 ? spent / total : static_cast<double>(k + 1) / static_cast<double>(order.size());
    shares.push_back(std::min(1.0, share));  // rounding of the running sum must not pass the end
  }
  return shares;
}

store::DetectionPoints detection_points(const std::vector<std::size_t>& evaluated, const std::vector<std::size_t>& baseline,
                                        const std::vector<const tcp::MergedResult*>& result_of) {
  store::DetectionPoints points;
  for (const auto* r : result_of) points.cycle_seconds += r->duration;
  points.qprio = detection_shares(evaluated, result_of, points.cycle_seconds);
  points.baseline = detection_shares(baseline, result_of, points.cycle_seconds);
  // The optimal order for this curve: every failing test first, shortest first (equal durations in index
  // order), then the rest in index order. Only the few failing tests need sorting.
  std::vector<std::size_t> optimal, rest;
  optimal.reserve(result_of.size());
  for (std::size_t i = 0; i < result_of.size(); ++i)
    (tcp::is_failure(result_of[i]->verdict) ? optimal : rest).push_back(i);
  std::stable_sort(optimal.begin(), optimal.end(),
                   [&](std::size_t a, std::size_t b) { return result_of[a]->duration < result_of[b]->duration; });
  optimal.insert(optimal.end(), rest.begin(), rest.end());
  points.optimal = detection_shares(optimal, result_of, points.cycle_seconds);
  return points;
}

// The tests of a cycle that are ranked and scored (skipped ones are neither), each with its result and
// its history (one lookup per test, by the caller, shared by the model's order and the baseline's).
struct RankedTests {
  std::vector<std::string_view> names;
  std::vector<const tcp::MergedResult*> result_of;  // by index into names
  std::vector<const tcp::TestHistory*> histories;   // by index into names
};

// The order of a cycle that says how it ran: the executed order's tests, then the served order's (a
// skipped test is not ranked, so not placed), then the ranked tests neither lists in the model's order
// with the change.
std::vector<std::size_t> given_order_then_model(const RankedTests& ranked, std::span<const std::string> executed,
                                                const std::optional<store::ServedOrder>& served,
                                                const tcp::Prioritizer& model, const tcp::ChangeSet& changes) {
  const std::size_t n = ranked.names.size();
  std::vector<std::size_t> order;
  order.reserve(n);
  std::unordered_map<std::string_view, std::size_t> index_of;
  index_of.reserve(n);
  for (std::size_t i = 0; i < n; ++i) index_of.emplace(ranked.names[i], i);
  std::vector<bool> placed(n, false);
  const auto place = [&](std::span<const std::string> leading) {
    for (const auto& name : leading) {
      const auto it = index_of.find(name);
      if (it != index_of.end() && !placed[it->second]) {
        placed[it->second] = true;
        order.push_back(it->second);
      }
    }
  };
  place(executed);
  if (served) place(served->order);
  std::vector<std::string_view> rest;
  std::vector<const tcp::TestHistory*> rest_histories;
  std::vector<std::size_t> rest_index;
  for (std::size_t i = 0; i < n; ++i) {
    if (!placed[i]) {
      rest.push_back(ranked.names[i]);
      rest_histories.push_back(ranked.histories[i]);
      rest_index.push_back(i);
    }
  }
  for (std::size_t k : model.rank(rest, rest_histories, changes)) order.push_back(rest_index[k]);
  return order;
}

// Whether the cycle ran everything it was asked about: no served order (posted without prioritize), or
// every test of the served order (every requested test, the selected ones first) is among its results,
// skipped ones included. A subset that left tests out does not show where the first failure falls.
bool ran_everything(std::span<const tcp::MergedResult> cycle, const std::optional<store::ServedOrder>& served) {
  if (!served) return true;
  if (served->order.size() > cycle.size()) return false;  // merged results have distinct names
  std::unordered_set<std::string_view> present;
  present.reserve(cycle.size());
  for (const auto& m : cycle) present.insert(m.test);
  return std::all_of(served->order.begin(), served->order.end(),
                     [&](const std::string& test) { return present.contains(test); });
}

}  // namespace

store::Evaluation evaluate_cycle(std::span<const tcp::MergedResult> cycle, std::span<const tcp::Prioritizer::TestId> ids,
                                 const std::optional<store::ServedOrder>& served, const tcp::Prioritizer& model,
                                 const tcp::ChangeSet& changes, std::span<const std::string> executed,
                                 std::span<const tcp::ChangeSignal> signals, tcp::PriorOrders* orders) {
  RankedTests ranked;
  ranked.names.reserve(cycle.size());
  ranked.result_of.reserve(cycle.size());
  ranked.histories.reserve(cycle.size());
  std::vector<tcp::ChangeSignal> ranked_signals;  // by index into names, when the caller read the change
  const bool read_by_caller = !changes.empty() && !signals.empty();
  if (read_by_caller) ranked_signals.reserve(cycle.size());
  for (std::size_t k = 0; k < cycle.size(); ++k) {
    const auto& m = cycle[k];
    if (m.verdict == tcp::Verdict::skipped) continue;
    ranked.names.push_back(m.test);
    ranked.result_of.push_back(&m);
    ranked.histories.push_back(model.history_at(ids[k]));
    if (read_by_caller) ranked_signals.push_back(signals[k]);
  }
  store::Evaluation evaluation;
  // The model's order of every ranked test with the change (read once when the caller already did), and
  // whether the change moved it: a served order may come from an older model, so the question is asked of
  // the model's own order in every case.
  std::optional<tcp::Prioritizer::ChangeMovedOrder> with_change;
  if (!changes.empty()) {
    const std::vector<tcp::ChangeSignal> read =
        read_by_caller ? std::vector<tcp::ChangeSignal>{} : model.change_signals_of(ranked.names, ranked.histories, changes);
    with_change =
        model.rank_and_compare(ranked.names, ranked.histories, read_by_caller ? ranked_signals : read, orders);
    evaluation.change_moved_order = with_change->moved;
  }
  std::vector<std::size_t> order;
  if (served || !executed.empty()) {
    evaluation.source = !executed.empty() ? store::EvaluationSource::executed : store::EvaluationSource::served;
    order = given_order_then_model(ranked, executed, served, model, changes);
  } else {
    evaluation.source = store::EvaluationSource::model;
    order = with_change ? std::move(with_change->order) : model.rank(ranked.names, ranked.histories);
  }

  const store::OrderScores scores = score_order(order, ranked.result_of);
  evaluation.apfd = scores.apfd;
  evaluation.apfdc = scores.apfdc;
  evaluation.nrpa = scores.nrpa;
  evaluation.first_failure_seconds = scores.first_failure_seconds;
  const std::vector<std::size_t> baseline_order =
      tcp::latest_failure_order(std::span<const std::string_view>(ranked.names), ranked.histories, model);
  evaluation.baseline =
      store::BaselineEvaluation{std::string(kShadowBaseline), score_order(baseline_order, ranked.result_of)};
  evaluation.detection = detection_points(order, baseline_order, ranked.result_of);
  evaluation.detection->ran_everything = ran_everything(cycle, served);
  return evaluation;
}

}  // namespace qprio::server
