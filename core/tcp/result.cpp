#include "core/tcp/result.h"

#include <unordered_map>

namespace qprio::tcp {

namespace {

// Keeps the first position of each feature name and the latest value, so a retry that
// reports fresher metrics overrides the earlier run without reordering the list.
void fold_features(FeatureList& into, const FeatureList& from) {
  if (into.empty()) {
    into = from;  // the common case: a single run per test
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

}  // namespace

std::vector<MergedResult> merge_retries(std::span<const TestResult> results) {
  std::vector<MergedResult> merged;
  std::vector<RunOutcomes> outcomes;
  merged.reserve(results.size());
  outcomes.reserve(results.size());
  std::unordered_map<std::string_view, std::size_t> index_of;
  index_of.reserve(results.size());

  for (const TestResult& run : results) {
    auto [it, inserted] = index_of.try_emplace(run.test, merged.size());
    if (inserted) {
      MergedResult entry;
      entry.test = run.test;
      merged.push_back(std::move(entry));
      outcomes.emplace_back();
    }
    MergedResult& entry = merged[it->second];
    RunOutcomes& seen = outcomes[it->second];
    ++entry.runs;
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

}  // namespace qprio::tcp
