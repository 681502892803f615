#include "server/service/cycle_conflict.h"

#include <algorithm>
#include <string_view>
#include <unordered_set>
#include <vector>

namespace qprio::server {

namespace {

std::string tests_word(std::size_t n) { return n == 1 ? "1 test" : std::to_string(n) + " tests"; }

struct ResultCounts {
  std::size_t added = 0, missing = 0, verdicts = 0, durations = 0, flaky = 0;
};

// Both sides by name (the stored results are read in byte order of the names) in one merge.
ResultCounts compare_results(std::span<const tcp::MergedResult> merged, const std::vector<store::ResultRecord>& stored) {
  std::vector<const tcp::MergedResult*> posted;
  posted.reserve(merged.size());
  for (const auto& m : merged) posted.push_back(&m);
  std::sort(posted.begin(), posted.end(), [](const auto* a, const auto* b) { return a->test < b->test; });
  std::vector<const store::ResultRecord*> recorded;
  recorded.reserve(stored.size());
  for (const auto& r : stored) recorded.push_back(&r);
  std::sort(recorded.begin(), recorded.end(), [](const auto* a, const auto* b) { return a->test < b->test; });
  std::unordered_set<std::string_view> errors;
  for (const auto& m : merged)
    if (m.verdict == tcp::Verdict::error) errors.insert(m.test);
  const auto took_over = [&](const store::ResultRecord& r) {
    if (r.verdict != tcp::Verdict::error || errors.empty()) return false;
    const std::string_view name = r.test;
    for (std::size_t at = name.find("::"); at != std::string_view::npos; at = name.find("::", at + 2))
      if (errors.contains(name.substr(0, at))) return true;
    return false;  // (one taken over by its file alone cannot be told from a missing test: counted)
  };
  ResultCounts counts;
  std::size_t i = 0, j = 0;
  while (i < posted.size() || j < recorded.size()) {
    if (j == recorded.size() || (i < posted.size() && posted[i]->test < recorded[j]->test)) {
      ++counts.added;
      ++i;
    } else if (i == posted.size() || recorded[j]->test < posted[i]->test) {
      // A test that took over a posted collection error's failure was recorded by the daemon, not posted.
      if (!took_over(*recorded[j])) ++counts.missing;
      ++j;
    } else {
      const tcp::MergedResult& p = *posted[i++];
      const store::ResultRecord& r = *recorded[j++];
      if (p.verdict != r.verdict) ++counts.verdicts;
      if (p.duration != r.duration) ++counts.durations;
      if (p.flaky != r.flaky) ++counts.flaky;
    }
  }
  return counts;
}

}  // namespace

std::string describe_cycle_difference(const CycleRequest& request, std::span<const tcp::MergedResult> merged,
                                      const std::optional<store::CycleResults>& stored) {
  if (!stored) return "the recorded cycle was deleted meanwhile: post it again";
  std::vector<std::string> parts;
  if (stored->results_pruned) {
    parts.push_back("its results were pruned by retention and cannot be compared");
  } else {
    const ResultCounts c = compare_results(merged, stored->results);
    if (c.added > 0 || c.missing > 0) {
      parts.push_back("tests differ: " + std::to_string(c.added) + " added, " + std::to_string(c.missing) + " missing");
    }
    if (c.verdicts > 0) parts.push_back("verdicts of " + tests_word(c.verdicts) + " differ");
    if (c.durations > 0) {
      std::string part = "durations of " + tests_word(c.durations) + " differ";
      if (c.verdicts == 0) part += ", verdicts equal";
      parts.push_back(std::move(part));
    }
    if (c.flaky > 0) parts.push_back("flaky marks of " + tests_word(c.flaky) + " differ");
  }
  if (request.revision != stored->revision) parts.push_back("revision differs");
  // A cycle posted without changed files keeps those of its served order: only given ones are compared.
  if (!request.changed_files.empty() && request.changed_files != stored->changed_files) {
    parts.push_back("changed_files differ");
  }
  if (request.executed_order != stored->executed_order) parts.push_back("executed_order differs");
  if (parts.empty()) parts.push_back("the results' features, files or retries differ (the stored fields are equal)");
  std::string out;
  for (const auto& part : parts) {
    if (!out.empty()) out += "; ";
    out += part;
  }
  return out;
}

}  // namespace qprio::server
