// The quality of prioritize's shards on a real CI history replayed through the API: for every cycle
// of a dataset (default iofrol), POST prioritize with the cycle's tests and "shards": N (default 4),
// then POST the cycle's results, as a CI system running N parallel jobs would. Reports, over all
// cycles, the expected makespan (the longest shard's expected_seconds) against the perfect balance
// (the sum / N), the same with the cycle's actual durations, and, over cycles with failures, the
// time to the first failure: unsharded order, the earliest over the N shards run in parallel, and
// in the slowest shard. Prints one JSON object.
//   build/bin/shard_replay_bench [dataset.csv (default ../shared/data/tp_rl/iofrol.csv)] [shards]
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "bench/in_process_daemon.h"
#include "core/replay/dataset.h"
#include "core/tcp/result.h"

namespace {

using nlohmann::json;

// Seconds spent in `tests` (run in that order) up to and including the first failing one.
std::optional<double> first_failure_seconds(const std::vector<std::string>& tests,
                                            const std::map<std::string, qprio::tcp::MergedResult>& cycle) {
  double t = 0;
  for (const auto& name : tests) {
    const auto& r = cycle.at(name);
    t += r.duration;
    if (r.failed()) return t;
  }
  return std::nullopt;
}

struct Mean {
  double sum = 0;
  std::size_t n = 0;
  void add(double x) {
    sum += x;
    ++n;
  }
  json value() const { return n ? json(sum / static_cast<double>(n)) : json(nullptr); }
};

// One cycle's prioritize answer, measured against the cycle's own durations and verdicts.
struct ShardTotals {
  std::size_t shards = 0;
  double expected_makespan = 0, expected_sum = 0, actual_makespan = 0, actual_sum = 0;
  Mean ratio_expected, ratio_actual, ratio_bound, unsharded_ff, parallel_ff, slowest_ff, slowest_ff_unsharded;
  std::size_t cycles = 0, failing_cycles = 0, slowest_with_failure = 0;

  void add_cycle(const json& answer, const std::map<std::string, qprio::tcp::MergedResult>& by_name) {
    const std::vector<std::string> order = answer["order"];
    double e_max = 0, e_sum = 0, a_max = 0, a_sum = 0, slowest_expected = -1, longest = 0;
    std::vector<std::string> slowest;
    std::optional<double> earliest;
    for (const auto& shard : answer["shards"]) {
      const std::vector<std::string> share = shard["tests"];
      const double e = shard["expected_seconds"];
      double a = 0;
      for (const auto& t : share) {
        a += by_name.at(t).duration;
        longest = std::max(longest, by_name.at(t).duration);
      }
      e_max = std::max(e_max, e);
      e_sum += e;
      a_max = std::max(a_max, a);
      a_sum += a;
      if (e > slowest_expected) {
        slowest_expected = e;
        slowest = share;
      }
      if (auto ff = first_failure_seconds(share, by_name)) earliest = earliest ? std::min(*earliest, *ff) : *ff;
    }
    const double n = static_cast<double>(shards);
    ++cycles;
    expected_makespan += e_max;
    expected_sum += e_sum;
    actual_makespan += a_max;
    actual_sum += a_sum;
    if (e_sum > 0) ratio_expected.add(e_max / (e_sum / n));
    if (a_sum > 0) {
      ratio_actual.add(a_max / (a_sum / n));
      // No split beats the longest test: the makespan against the best any split could do.
      ratio_bound.add(a_max / std::max(a_sum / n, longest));
    }
    if (auto ff = first_failure_seconds(order, by_name)) {
      ++failing_cycles;
      unsharded_ff.add(*ff);
      parallel_ff.add(*earliest);
      if (auto s = first_failure_seconds(slowest, by_name)) {
        ++slowest_with_failure;
        slowest_ff.add(*s);
        slowest_ff_unsharded.add(*ff);
      }
    }
  }

  json report(const std::string& path) const {
    const double n = static_cast<double>(shards);
    return {{"dataset", path},
            {"shards", shards},
            {"cycles", cycles},
            {"expected",
             {{"makespan_sum", expected_makespan},
              {"perfect_balance_sum", expected_sum / n},
              {"makespan_over_perfect", expected_makespan / (expected_sum / n)},
              {"mean_cycle_makespan_over_perfect", ratio_expected.value()}}},
            {"actual",
             {{"makespan_sum", actual_makespan},
              {"perfect_balance_sum", actual_sum / n},
              {"makespan_over_perfect", actual_makespan / (actual_sum / n)},
              {"mean_cycle_makespan_over_perfect", ratio_actual.value()},
              {"mean_cycle_makespan_over_max_of_perfect_and_longest_test", ratio_bound.value()}}},
            {"first_failure",
             {{"cycles_with_failures", failing_cycles},
              {"mean_unsharded_seconds", unsharded_ff.value()},
              {"mean_earliest_shard_seconds", parallel_ff.value()},
              {"cycles_whose_slowest_shard_fails", slowest_with_failure},
              {"mean_slowest_shard_seconds", slowest_ff.value()},
              {"mean_unsharded_seconds_same_cycles", slowest_ff_unsharded.value()}}}};
  }
};

}  // namespace

int main(int argc, char** argv) {
  // Run from the checkout: the reference data lives beside it.
  const std::string path = argc > 1 ? argv[1] : std::string("../shared/data/tp_rl/iofrol.csv");
  const std::size_t shards = argc > 2 ? std::stoul(argv[2]) : 4;
  const qprio::replay::Dataset dataset = qprio::replay::read_dataset(path, qprio::replay::Format::automatic);
  qprio::bench::InProcessDaemon daemon;
  auto cli = daemon.client();
  const std::string project = "/api/v1/projects/shards";
  ShardTotals totals;
  totals.shards = shards;
  for (const auto& c : dataset.cycles) {
    std::map<std::string, qprio::tcp::MergedResult> by_name;
    std::vector<std::string> tests;
    json results = json::array();
    for (const auto& m : qprio::tcp::merge_retries(c.results)) {
      results.push_back({{"test", m.test}, {"verdict", std::string(qprio::tcp::to_string(m.verdict))}, {"duration", m.duration}});
      if (m.skipped()) continue;
      tests.push_back(m.test);
      by_name.emplace(m.test, m);
    }
    if (tests.empty()) continue;
    auto ranked = cli.Post(project + "/prioritize", json({{"tests", tests}, {"cycle", c.id}, {"shards", shards}}).dump(),
                           "application/json");
    if (!ranked || ranked->status != 200) {
      std::cerr << "prioritize failed on cycle " << c.id << "\n";
      return 1;
    }
    totals.add_cycle(json::parse(ranked->body), by_name);
    auto posted = cli.Post(project + "/cycles", json({{"cycle", c.id}, {"results", results}}).dump(), "application/json");
    if (!posted || (posted->status != 201 && posted->status != 200)) {
      std::cerr << "cycle " << c.id << " was not recorded\n";
      return 1;
    }
  }
  std::cout << totals.report(path).dump(2) << "\n";
  return 0;
}
