// Cycle evaluation: how early the order a cycle ran in found its failures, scored before the model
// learns the cycle — the order prioritize served for the cycle id, else the order the model gives —
// beside the shadow baseline: the `latest_failure` rule's order from the same history, so every
// project shows whether qprio beats the simple rule. A cycle with changed files is ranked with them (the
// model's order, and the tests a served order left out), and its evaluation says whether they moved the
// model's order at all. Pure function of its arguments; thread-safe for distinct arguments.
#pragma once

#include <optional>
#include <span>
#include <string_view>

#include "core/tcp/change_set.h"
#include "core/tcp/prioritizer.h"
#include "core/tcp/result.h"
#include "server/store/records.h"

namespace qprio::server {

// The name the shadow baseline is stored and answered under.
inline constexpr std::string_view kShadowBaseline = "latest_failure";

// Skipped tests are neither ranked nor scored. Tests the job ran although prioritize was not asked
// about them are placed after the served ones, in the model's order.
store::Evaluation evaluate_cycle(std::span<const tcp::MergedResult> cycle, const std::optional<store::ServedOrder>& served,
                                 const tcp::Prioritizer& model);
// The same with ids[k] == model.id_of(cycle[k].test) (the caller looked each name up once), for a cycle
// that ran on `changes`. With changes, Evaluation::change_moved_order says whether the model's order of
// the cycle's ranked tests with them differs from its order without them; without, it is empty.
store::Evaluation evaluate_cycle(std::span<const tcp::MergedResult> cycle, std::span<const tcp::Prioritizer::TestId> ids,
                                 const std::optional<store::ServedOrder>& served, const tcp::Prioritizer& model,
                                 const tcp::ChangeSet& changes = {});

}  // namespace qprio::server
