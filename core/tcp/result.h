// TestResult / MergedResult: one test's verdict in one CI cycle, before and after merging retries.
// Plain values; no shared state.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/util/enum_names.h"

namespace qprio::tcp {

enum class Verdict : std::uint8_t { passed, failed, error, skipped };

// The one spelling of verdicts: the API, the CLI, the store's TEXT column and the replay readers.
inline constexpr auto kVerdictNames = util::make_enum_names<Verdict>(
    {{Verdict::passed, "passed"}, {Verdict::failed, "failed"}, {Verdict::error, "error"}, {Verdict::skipped, "skipped"}});

inline std::string_view to_string(Verdict v) noexcept { return kVerdictNames.name(v); }
inline std::optional<Verdict> parse_verdict(std::string_view text) noexcept { return kVerdictNames.parse(text); }
inline bool is_failure(Verdict v) noexcept { return v == Verdict::failed || v == Verdict::error; }

// Named numeric features supplied by the user (code metrics and the like).
using FeatureList = std::vector<std::pair<std::string, double>>;

struct TestResult {
  std::string test;
  Verdict verdict = Verdict::passed;
  double duration = 0.0;  // seconds, finite, >= 0
  FeatureList features;
  // The runner itself saw this run disagree with a rerun it reported inside the same result (a
  // Surefire flakyFailure: failed, then passed), so one passing run can still be a flaky one.
  bool flaky = false;
  // The test's source file, repository-relative, when the runner reports it (JUnit's `file`); empty when
  // unknown. Read by the change signals (core/tcp/change_signals.h): a test whose own file changed.
  std::string file;
};

// The result of one test in one cycle after merging every run of that name.
// Failed and skipped are read from the verdict, never stored beside it, so no result can say both
// "failed" and "passed".
struct MergedResult {
  std::string test;
  // skipped when every run was; failed when any run failed; error when the only failing runs errored;
  // passed otherwise.
  Verdict verdict = Verdict::passed;
  bool flaky = false;    // the attempts disagreed (some failed, some passed), or one came marked flaky
  std::uint32_t attempts = 0;  // results of this name in the cycle: the first run and its retries
  double duration = 0.0;  // sum over attempts
  FeatureList features;   // last value of each feature over the attempts
  std::string file;       // the first non-empty file of its attempts; empty when none said

  bool failed() const noexcept { return is_failure(verdict); }              // failed or errored
  bool skipped() const noexcept { return verdict == Verdict::skipped; }     // recorded, not ranked or scored
  // A failure that is evidence of a fault: failed, and not on a run that a rerun of the same code
  // contradicted. What the ranker learns from; a flaky failure is learned as a pass.
  bool real_failure() const noexcept { return failed() && !flaky; }
};

// Merges retries: the output holds one entry per distinct name, in order of first appearance.
std::vector<MergedResult> merge_retries(std::span<const TestResult> results);
// The same, moving the names and features out of `results` instead of copying them.
std::vector<MergedResult> merge_retries_consuming(std::vector<TestResult>&& results);

}  // namespace qprio::tcp
