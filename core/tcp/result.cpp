#include "core/tcp/result.h"

#include <type_traits>
#include <utility>

#include "core/util/name_index.h"

namespace qprio::tcp {

namespace {

// Keeps the first position of each feature name and the latest value, so a retry that
// reports fresher metrics overrides the earlier run without reordering the list.
template <class List>  // FeatureList& (moved from) or const FeatureList&
void fold_features(FeatureList& into, List&& from) {
  if (into.empty()) {
    into = std::forward<List>(from);  // the common case: a single run per test
    return;
  }
  for (const auto& [name, value] : from) {
    bool found = false;
    for (auto& [existing, old_value] : into) {
      if (existing == name) {
        old_value = value;
        found = true;
        break;
      }
    }
    if (!found) into.emplace_back(name, value);
  }
}

// Per merged entry: which non-skipped outcomes its runs showed, to decide flakiness.
struct RunOutcomes {
  bool all_skipped = true;
  bool any_failed = false;
  bool any_failed_verdict = false;  // a failing run said "failed", not only "error"
  bool any_passed = false;
  bool any_marked_flaky = false;
};

// Run: const TestResult (copied from) or TestResult (each name and feature list moved out once).
template <class Run>
std::vector<MergedResult> merge_runs(std::span<Run> results) {
  constexpr bool moving = !std::is_const_v<Run>;
  std::vector<MergedResult> merged;
  std::vector<RunOutcomes> outcomes;
  // Reserved in full: merged never reallocates, so its names stay where the index reads them.
  merged.reserve(results.size());
  outcomes.reserve(results.size());
  util::NameIndex index_of(results.size(), [&](std::uint32_t entry) -> std::string_view { return merged[entry].test; });

  for (std::size_t r = 0; r < results.size(); ++r) {
    Run& run = results[r];
    const std::uint32_t at = index_of.find_or_add(run.test, static_cast<std::uint32_t>(merged.size()));
    if (at == merged.size()) {
      MergedResult entry;
      if constexpr (moving)
        entry.test = std::move(run.test);
      else
        entry.test = run.test;
      merged.push_back(std::move(entry));
      outcomes.emplace_back();
    }
    MergedResult& entry = merged[at];
    RunOutcomes& seen = outcomes[at];
    ++entry.attempts;
    entry.duration += run.duration;
    seen.any_marked_flaky = seen.any_marked_flaky || run.flaky;
    if (run.verdict != Verdict::skipped) {
      seen.all_skipped = false;
      if (is_failure(run.verdict)) {
        seen.any_failed = true;
        seen.any_failed_verdict = seen.any_failed_verdict || run.verdict == Verdict::failed;
      } else {
        seen.any_passed = true;
      }
    }
    if (entry.file.empty() && !run.file.empty()) {
      if constexpr (moving)
        entry.file = std::move(run.file);
      else
        entry.file = run.file;
    }
    if constexpr (moving)
      fold_features(entry.features, std::move(run.features));
    else
      fold_features(entry.features, run.features);
  }
  for (std::size_t i = 0; i < merged.size(); ++i) {
    const RunOutcomes& seen = outcomes[i];
    merged[i].flaky = (seen.any_failed && seen.any_passed) || seen.any_marked_flaky;
    merged[i].verdict = seen.all_skipped         ? Verdict::skipped
                        : !seen.any_failed        ? Verdict::passed
                        : seen.any_failed_verdict ? Verdict::failed
                                                  : Verdict::error;
  }
  return merged;
}

}  // namespace

std::vector<MergedResult> merge_retries(std::span<const TestResult> results) { return merge_runs(results); }

std::vector<MergedResult> merge_retries_consuming(std::vector<TestResult>&& results) {
  return merge_runs(std::span<TestResult>(results));
}

}  // namespace qprio::tcp
