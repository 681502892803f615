// Seeded random TestViews and learned evidence for the ranking tests that check a fast path against its plain definition:
// many ties (few durations, recencies and names), edge values (zero and near-zero durations, eps, a zero
// Smith score) and, when asked, the change fields (levels with and without the own-file bit). One
// generator, so every such test draws from the same variety. Stateless apart from the caller's Rng.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/rl/rng.h"
#include "core/tcp/agent_model.h"
#include "core/tcp/change_signals.h"
#include "core/tcp/pair_state.h"

namespace qprio::testing {

// `names` is the pool the views' names are drawn from (repeats are ties on the last key).
inline std::vector<tcp::TestView> random_views(rl::Rng& rng, std::size_t n, const std::vector<std::string>& names,
                                               bool with_change = false) {
  const double durations[] = {0.0, 0.25, 1.0, 1.5, 3.0, 40.0, 1e-9};
  const std::uint32_t recencies[] = {1, 2, 3, 4, 5, 9, 10, 29, 30, 100, tcp::RuleKey::kNeverFailed};
  const std::uint8_t levels[] = {0, 0, 0, 1, 2, 4, 8, tcp::kOwnLevel, tcp::kOwnLevel | 5};
  std::vector<tcp::TestView> views;
  for (std::size_t i = 0; i < n; ++i) {
    tcp::TestView v;
    v.is_new = rng.below(4) == 0;
    v.flaky = rng.below(5) == 0;
    v.failures_last10 = static_cast<std::uint8_t>(rng.below(11));
    v.rule.runs_since_failure = v.is_new ? tcp::RuleKey::kNeverFailed : recencies[rng.below(11)];
    v.rule.expected_duration = durations[rng.below(7)];
    v.rule.name = names[rng.below(names.size())];
    v.eps = rng.below(2) == 0 ? 0.01 : 1e-9;
    v.smith_p = 0.05 * static_cast<double>(1 + rng.below(10));
    v.smith = rng.below(8) == 0 ? 0.0 : v.smith_p / (v.rule.expected_duration + v.eps);
    v.calibrated =
        rng.below(5) == 0 ? 0.0 : 0.1 * static_cast<double>(rng.below(4)) / (v.rule.expected_duration + v.eps);
    if (with_change) {
      v.change_level = levels[rng.below(9)];
      v.change_score = 0.1 * static_cast<double>(rng.below(5));
      v.change_evidence = 0.25 * static_cast<double>(rng.below(3));
    }
    v.finish();
    views.push_back(v);
  }
  return views;
}

// A model of `config` with `writes` random states written (repeats overwrite): gains of both signs, batch
// counts on both sides of the evidence gate, and both sizes of squared gain, so some decisions pass it.
inline tcp::AgentModel random_evidence(rl::Rng& rng, const tcp::AgentConfig& config, std::size_t writes) {
  tcp::AgentModel m = tcp::AgentModel::fresh(config);
  for (std::size_t k = 0; k < writes; ++k) {
    rl::StateValues& v = m.states.write(rng.below(m.states.states()));
    v.batches = static_cast<std::uint32_t>(rng.below(7));
    v.visits = 2 * v.batches;
    v.sum[1] = rng.uniform() - 0.5;
    v.sum[0] = rng.uniform() - 0.5;
    v.batch_gain_sq = rng.below(3) == 0 ? 1.0 : 1e-4;
  }
  return m;
}

}  // namespace qprio::testing
