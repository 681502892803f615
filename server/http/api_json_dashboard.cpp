// The dashboard's answers (server/http/api_json.h): overview, next, model, series, detection.
#include "server/http/api_json.h"
#include "server/service/model_mapping.h"

namespace qprio::server {

namespace {

using nlohmann::json;

json optional_number(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }


// The reasons the pending change gives for a test's place in the next order: each sentence written here
// only (the dashboard shows them as they are).
json change_reasons(const NextOrderEntry& e) {
  json reasons = json::array();
  if (e.own_file_changed) reasons.push_back("its file changed");
  if (e.co_failure) {
    reasons.push_back("failed " + std::to_string(e.co_failure->failures) + " of the " +
                      std::to_string(e.co_failure->changes) + " times " + e.co_failure->key + " changed");
  }
  return reasons;
}

}  // namespace

json series_json(const std::vector<store::CycleSeriesRow>& rows) {
  json cycles = json::array();
  for (const auto& r : rows) {
    const store::OrderScores none;
    const auto& e = r.evaluation;
    const store::OrderScores& b = e.baseline ? e.baseline->scores : none;
    cycles.push_back({{"seq", r.seq},
                      {"cycle", r.cycle},
                      {"created_at", r.created_at_ms},
                      {"tests", r.tests},
                      {"failures", r.failures},
                      {"changed_files", r.changed_files},
                      {"change_moved_order", e.change_moved_order ? json(*e.change_moved_order) : json(nullptr)},
                      {"cycle_seconds", optional_number(r.cycle_seconds)},
                      {"source", std::string(store::to_string(e.source))},
                      {"apfd", optional_number(e.apfd)},
                      {"apfdc", optional_number(e.apfdc)},
                      {"first_failure_seconds", optional_number(e.first_failure_seconds)},
                      {"baseline", e.baseline ? json(e.baseline->name) : json(nullptr)},
                      {"baseline_apfd", optional_number(b.apfd)},
                      {"baseline_apfdc", optional_number(b.apfdc)},
                      {"baseline_first_failure_seconds", optional_number(b.first_failure_seconds)}});
  }
  return {{"cycles", std::move(cycles)}};
}

json detection_json(const DetectionCurve& c) {
  auto points = [&](const std::vector<double>& y) {
    json out = json::array();
    for (std::size_t k = 0; k < c.x.size(); ++k) out.push_back(json::array({c.x[k], y[k]}));
    return out;
  };
  return {{"cycles", c.cycles},
          {"failures", c.failures},
          {"qprio", points(c.qprio)},
          {"baseline", points(c.baseline)},
          {"optimal", points(c.optimal)}};
}

json next_order_json(const std::string& project, const NextOrder& next) {
  json order = json::array();
  for (const auto& e : next.order) {
    order.push_back({{"test", e.test},
                     {"new_test", e.new_test},
                     {"last_failure_cycles_ago",
                      e.last_failure_cycles_ago ? json(*e.last_failure_cycles_ago) : json(nullptr)},
                     {"runs_since_failure", e.runs_since_failure ? json(*e.runs_since_failure) : json(nullptr)},
                     {"failures_last_10", e.failures_last_10},
                     {"flaky_runs", e.flaky_runs},
                     {"expected_duration", e.expected_duration},
                     {"file_changed", e.own_file_changed},
                     {"co_failure", e.co_failure ? json{{"key", e.co_failure->key},
                                                        {"failures", e.co_failure->failures},
                                                        {"changes", e.co_failure->changes}}
                                                 : json(nullptr)},
                     {"reasons", change_reasons(e)}});
  }
  return {{"project", project},
          {"model_version", next.model_version},
          {"tests", next.tests},
          {"pending_cycle", next.pending_cycle ? json(*next.pending_cycle) : json(nullptr)},
          {"changed_files", next.changed_files},
          {"order", std::move(order)}};
}

json model_json(const std::string& project, const ModelInfo& m) {
  return {{"project", project},
          {"model_version", m.version},
          {"cycles_seen", m.cycles_seen},
          {"failing_cycles", m.failing_cycles},
          {"pairs_trained", m.pairs_trained},
          {"known_tests", m.known_tests},
          {"hyperparameters", nlohmann::json::parse(hyperparameters_text(m.config))}};
}

json overview_json(const std::vector<store::ProjectOverview>& rows, std::size_t window) {
  json projects = json::array();
  for (const auto& o : rows) {
    json trend = json::array();
    for (const auto& v : o.apfdc_trend) trend.push_back(optional_number(v));
    projects.push_back({{"project", o.counts.project},
                        {"cycles", o.counts.cycles},
                        {"tests", o.counts.tests},
                        {"failures", o.counts.failures},
                        {"model_version", o.counts.model_version},
                        {"last_cycle", o.counts.last_cycle ? json(*o.counts.last_cycle) : json(nullptr)},
                        {"last_cycle_at", o.last_cycle_at_ms ? json(*o.last_cycle_at_ms) : json(nullptr)},
                        {"failing_cycles", o.failing_cycles},
                        {"mean_apfdc", optional_number(o.mean_apfdc)},
                        {"mean_baseline_apfdc", optional_number(o.mean_baseline_apfdc)},
                        {"apfdc_trend", std::move(trend)}});
  }
  return {{"window", window}, {"projects", std::move(projects)}};
}

}  // namespace qprio::server
