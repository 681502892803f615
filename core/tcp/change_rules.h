// Change rules: the one-line orders that read a cycle's change beside the history, the baselines a
// change-aware ranker is measured against. own_file_changed: the tests whose own file changed
// (test_file.h, own_file_changed) first, each group in latest_failure order. Pure functions; thread-safe.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "core/tcp/change_set.h"
#include "core/tcp/test_history.h"

namespace qprio::tcp {

class Prioritizer;

// `histories` as p.histories_of(tests) returned them; a test's file is its history's (none for a new test).
std::vector<std::size_t> own_file_changed_order(std::span<const std::string> tests,
                                                std::span<const TestHistory* const> histories, const ChangeSet& changes,
                                                const Prioritizer& p);

}  // namespace qprio::tcp
