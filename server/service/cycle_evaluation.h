// Cycle evaluation: how early the order a cycle ran in found its failures, scored before the model
// learns the cycle — the order the runner reported it ran, else the order prioritize served for the
// cycle id, else the order the model gives —
// beside the shadow baseline: the `latest_failure` rule's order from the same history, so every
// project shows whether qprio beats the simple rule. A cycle with changed files is ranked with them (the
// model's order, and the tests a served order left out), and its evaluation says whether they moved the
// model's order at all. Pure function of its arguments; thread-safe for distinct arguments.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "core/tcp/change_set.h"
#include "core/tcp/prioritizer.h"
#include "core/tcp/result.h"
#include "server/store/records.h"

namespace qprio::server {

// The name the shadow baseline is stored and answered under.
inline constexpr std::string_view kShadowBaseline = "latest_failure";

// Skipped tests are neither ranked nor scored. Tests the job ran although prioritize was not asked
// about them are placed after the served ones, in the model's order. With an executed order (the order
// the runner reported, distinct names of the cycle's results) that order is scored instead: its tests
// first, then the results it does not list in the served order, then in the model's ("executed").
// ids[k] == model.id_of(cycle[k].test) (the caller looked each name up once); the cycle ran on `changes`. Evaluation::detection->ran_everything says whether the cycle had no served order
// or its results hold every test of the served order (skipped ones count). With changes, Evaluation::change_moved_order says whether the model's order of
// the cycle's ranked tests with them differs from its order without them; without, it is empty.
// `signals`, when given, is model.cycle_change_signals(cycle, ids, changes): the change as the learning
// reads it, read once for both (empty: read here). `orders`, when given, keeps the prior orders the
// ranking with the change sorted, for the learning of the same cycle (Prioritizer::learn).
store::Evaluation evaluate_cycle(std::span<const tcp::MergedResult> cycle, std::span<const tcp::Prioritizer::TestId> ids,
                                 const std::optional<store::ServedOrder>& served, const tcp::Prioritizer& model,
                                 const tcp::ChangeSet& changes = {}, std::span<const std::string> executed = {},
                                 std::span<const tcp::ChangeSignal> signals = {}, tcp::PriorOrders* orders = nullptr);

}  // namespace qprio::server
