#include "core/tcp/collection_errors.h"

#include <string>
#include <unordered_set>

namespace qprio::tcp {

bool belongs_to(std::string_view error_id, std::string_view test, std::string_view file) noexcept {
  if (!file.empty() && file == error_id) return true;
  return test.size() > error_id.size() + 2 && test.starts_with(error_id) &&
         test.substr(error_id.size(), 2) == "::";
}

std::vector<MergedResult> collection_error_results(std::span<const MergedResult> cycle, const Prioritizer& model) {
  std::unordered_set<std::string_view> errors;
  for (const MergedResult& r : cycle)
    if (r.verdict == Verdict::error) errors.insert(r.test);
  if (errors.empty()) return {};
  std::unordered_set<std::string_view> reported;
  reported.reserve(cycle.size());
  for (const MergedResult& r : cycle) reported.insert(r.test);
  std::vector<MergedResult> out;
  // One pass over the project's tests, each looked up at its file and at every "::" of its id.
  model.for_each_history([&](std::string_view name, const TestHistory& h) {
    if (!h.known() || reported.contains(name)) return;
    bool hit = !h.file.empty() && errors.contains(h.file);
    for (std::size_t at = name.find("::"); !hit && at != std::string_view::npos; at = name.find("::", at + 2))
      hit = at > 0 && errors.contains(name.substr(0, at));
    if (!hit) return;
    MergedResult r;
    r.test = std::string(name);
    r.verdict = Verdict::error;
    r.duration = model.expected_duration(&h);
    r.attempts = 1;
    r.file = h.file;
    out.push_back(std::move(r));
  });
  return out;
}

}  // namespace qprio::tcp
