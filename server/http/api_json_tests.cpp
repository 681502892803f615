// The per-test views' answers (server/http/api_json.h): GET .../tests, .../tests/{test}, .../flaky.
#include "server/http/api_json.h"
#include "server/http/json_text.h"

namespace qprio::server {

namespace {

// The members of a tests entry (the caller opens and closes the object).
void write_summary_members(JsonText& w, const TestSummary& t) {
  w.key("expected_duration").value(t.expected_duration);
  w.key("failure_rate").value(t.failure_rate);
  w.key("failures").value(t.failures);
  if (t.file) w.key("file").value(*t.file);  // only when known: answers of tests without one are unchanged
  w.key("flaky_runs").value(t.flaky_runs);
  w.key("flip_rate").value(t.flip_rate);
  w.key("last_failure_cycle").value(t.last_failure_cycle);
  w.key("last_seen_cycle").value(t.last_seen_cycle);
  w.key("runs").value(t.runs);
  w.key("runs_since_failure").value(t.runs_since_failure);
  w.key("test").value(t.test);
}

}  // namespace

std::string tests_json(const std::string& project, const TestsQuery& query, const TestList& list) {
  JsonText w(256 + list.tests.size() * 320);
  w.begin_object();
  w.key("project").value(project);
  w.key("sort").value(kTestSortNames.name(query.sort));
  w.key("tests").begin_array();
  for (const auto& t : list.tests) {
    w.begin_object();
    write_summary_members(w, t);
    w.end_object();
  }
  w.end_array();
  w.key("total").value(static_cast<std::uint64_t>(list.total));
  w.end_object();
  return std::move(w).take();
}

std::string test_detail_json(const std::string& project, const TestDetail& detail) {
  JsonText w(512 + detail.results.size() * 96);
  w.begin_object();
  write_summary_members(w, detail.summary);
  w.key("project").value(project);
  w.key("results").begin_array();
  for (const auto& r : detail.results) {
    w.begin_object();
    w.key("cycle").value(r.cycle);
    w.key("duration").value(r.duration);
    w.key("flaky").value(r.flaky);
    w.key("runs").value(r.runs);
    w.key("verdict").value(tcp::to_string(r.verdict));
    w.end_object();
  }
  w.end_array();
  w.end_object();
  return std::move(w).take();
}

std::string flaky_json(const std::string& project, std::size_t window, const std::vector<FlakyTest>& tests) {
  std::size_t bytes = 256;
  for (const auto& t : tests) bytes += 160 + t.test.size() + t.evidence.size() * 96;
  JsonText w(bytes);
  w.begin_object();
  w.key("project").value(project);
  w.key("tests").begin_array();
  for (const auto& t : tests) {
    w.begin_object();
    w.key("evidence").begin_array();
    for (const auto& e : t.evidence) {
      w.begin_object();
      w.key("cycle").value(e.cycle);
      if (e.other_cycle) {
        w.key("other_cycle").value(*e.other_cycle);
        w.key("reason").value("revision");
        w.key("revision").value(e.revision);
      } else {
        w.key("reason").value("reruns");
      }
      w.end_object();
    }
    w.end_array();
    w.key("flaky_rate").value(t.flaky_rate);
    w.key("flaky_runs").value(static_cast<std::uint64_t>(t.flaky_runs));
    w.key("last_flaky_cycle").value(t.last_flaky_cycle);
    w.key("runs").value(static_cast<std::uint64_t>(t.runs));
    w.key("test").value(t.test);
    w.end_object();
  }
  w.end_array();
  w.key("window").value(static_cast<std::uint64_t>(window));
  w.end_object();
  return std::move(w).take();
}

}  // namespace qprio::server
