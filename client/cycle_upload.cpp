#include "client/cycle_upload.h"

#include <unordered_map>

namespace qprio::client {

namespace {

nlohmann::json run(const std::string& test, tcp::Verdict verdict, double duration) {
  return {{"test", test}, {"verdict", std::string(tcp::to_string(verdict))}, {"duration", duration}};
}

nlohmann::json flaky_run(const std::string& test, tcp::Verdict verdict, double duration) {
  nlohmann::json r = run(test, verdict, duration);
  r["flaky"] = true;
  return r;
}

}  // namespace

IdFormat default_id_format(const JunitReport& report) noexcept {
  return report.written_by_pytest ? IdFormat::pytest : IdFormat::canonical;
}

CycleUpload build_cycle_upload(const std::string& cycle, std::span<const JunitReport> reports,
                               std::optional<IdFormat> requested, const FileExists& exists,
                               const SourceFileNamer& source_file) {
  CycleUpload upload;
  nlohmann::json results = nlohmann::json::array();
  struct Seen {
    bool failed = false;
    bool passed = false;
    bool marked_flaky = false;
  };
  std::unordered_map<std::string, Seen> seen;
  for (const JunitReport& report : reports) {
    const IdFormat format = requested.value_or(default_id_format(report));
    CtestIdNormalizer normalize;
    for (const JunitCase& c : report.cases) {
      std::string id = make_test_id(format, c.identity, exists);
      if (format == IdFormat::ctest) id = normalize(id);
      ++upload.results;
      const auto [at, first] = seen.try_emplace(id);
      if (first) upload.executed_order.push_back(id);
      Seen& s = at->second;
      if (tcp::is_failure(c.verdict)) {
        ++upload.failures;
        s.failed = true;
      } else if (c.verdict == tcp::Verdict::skipped) {
        ++upload.skipped;
      } else {
        s.passed = true;
      }
      const std::size_t first_run = results.size();
      if (c.flaky) {
        s.marked_flaky = true;
        results.push_back(flaky_run(id, c.verdict, c.duration));
      } else {
        results.push_back(run(id, c.verdict, c.duration));
      }
      for (const double d : c.rerun_failed_runs) results.push_back(run(id, c.verdict, d));
      // Every run of the case says its file: qpriod keeps the first non-empty one of a test's runs.
      if (!c.identity.file.empty()) {
        const std::string file = source_file ? source_file(c.identity.file) : c.identity.file;
        if (!file.empty())
          for (std::size_t k = first_run; k < results.size(); ++k) results[k]["file"] = file;
      }
    }
  }
  for (const auto& [id, s] : seen)
    if ((s.failed && s.passed) || s.marked_flaky) ++upload.flaky;
  upload.runs_sent = results.size();
  upload.body = {{"cycle", cycle}, {"results", std::move(results)}};
  return upload;
}

}  // namespace qprio::client
