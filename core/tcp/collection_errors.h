// Collection errors: a module that failed to import is reported under a file-level id
// (`tests/test_broken.py`, verdict error) instead of its tests, which the runner never collected. The
// file's known tests take over that failure: each is recorded as errored in the cycle, so they lead the
// next order once the file imports again, while the file's id, which only ever errored, trails once it
// is absent (Prioritizer::trails_others). Pure functions; thread-safe for distinct arguments.
#pragma once

#include <span>
#include <string_view>
#include <vector>

#include "core/tcp/prioritizer.h"
#include "core/tcp/result.h"

namespace qprio::tcp {

// Whether the test `test` (recorded with source file `file`, empty when none) belongs to the node
// `error_id` of the suite: its id starts with `error_id` followed by "::" (a file, or a class of it),
// or its file is `error_id`.
bool belongs_to(std::string_view error_id, std::string_view test, std::string_view file) noexcept;

// The results the cycle's errors stand for: for every result with verdict error, each test the model
// has run before (skipped-only tests excluded: they would not have run) that belongs_to it and is not
// among the cycle's results, as an errored result with the test's expected duration and file. In the
// model's id order; empty (after one pass over the cycle) when the cycle has no error.
std::vector<MergedResult> collection_error_results(std::span<const MergedResult> cycle, const Prioritizer& model);

}  // namespace qprio::tcp
