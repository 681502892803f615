#include "server/http/api_json.h"

#include <optional>
#include <string_view>

#include "server/http/json_text.h"

namespace qprio::server {

namespace {

using nlohmann::json;

json optional_number(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

json baseline_json(const store::BaselineEvaluation& b) {
  return {{"name", b.name},
          {"apfd", optional_number(b.scores.apfd)},
          {"apfdc", optional_number(b.scores.apfdc)},
          {"nrpa", optional_number(b.scores.nrpa)},
          {"first_failure_seconds", optional_number(b.scores.first_failure_seconds)}};
}

// The POST cycles answer's "evaluation" object.
json evaluation_json(const store::Evaluation& e) {
  json out = {{"apfd", optional_number(e.apfd)},
              {"apfdc", optional_number(e.apfdc)},
              {"nrpa", optional_number(e.nrpa)},
              {"source", std::string(store::to_string(e.source))},
              {"first_failure_seconds", optional_number(e.first_failure_seconds)}};
  out["baseline"] = e.baseline ? baseline_json(*e.baseline) : json(nullptr);
  return out;
}

// One row of GET evaluation: flat columns, so the rows chart and export as they are.
json evaluation_row_json(const store::Evaluation& e) {
  const store::OrderScores none;
  const store::OrderScores& b = e.baseline ? e.baseline->scores : none;
  return {{"apfd", optional_number(e.apfd)},
          {"apfdc", optional_number(e.apfdc)},
          {"nrpa", optional_number(e.nrpa)},
          {"source", std::string(store::to_string(e.source))},
          {"first_failure_seconds", optional_number(e.first_failure_seconds)},
          {"baseline", e.baseline ? json(e.baseline->name) : json(nullptr)},
          {"baseline_apfd", optional_number(b.apfd)},
          {"baseline_apfdc", optional_number(b.apfdc)},
          {"baseline_nrpa", optional_number(b.nrpa)},
          {"baseline_first_failure_seconds", optional_number(b.first_failure_seconds)}};
}

json counts_json(const store::ProjectCounts& c) {
  return {{"project", c.project},
          {"cycles", c.cycles},
          {"tests", c.tests},
          {"failures", c.failures},
          {"model_version", c.model_version},
          {"last_cycle", c.last_cycle ? json(*c.last_cycle) : json(nullptr)}};
}

// The prioritize answer's "subset" object.
json subset_json(const SubsetInfo& s) {
  json out = {{"share", s.share},
              {"expected_seconds", s.expected_seconds},
              {"total_expected_seconds", s.total_expected_seconds}};
  if (s.time_budget) out["time_budget"] = *s.time_budget;
  if (s.time_share) out["time_share"] = *s.time_share;
  if (s.confidence) out["confidence"] = *s.confidence;
  if (s.cycles) out["cycles"] = *s.cycles;
  if (s.requested_cycles) out["requested_cycles"] = *s.requested_cycles;
  if (s.forced_first) out["forced_first"] = true;
  if (s.reason) out["reason"] = *s.reason;
  return out;
}

json figures_json(const SubsetFigures& f) {
  return {{"share", optional_number(f.share)},
          {"failing_cycles_caught", optional_number(f.failing_cycles_caught)},
          {"failures_caught", optional_number(f.failures_caught)},
          {"median_first_failure_seconds", optional_number(f.median_first_failure_seconds)},
          {"time_saved", optional_number(f.time_saved)},
          {"seconds_saved", optional_number(f.seconds_saved)}};
}

}  // namespace

std::string status_json(std::string_view status) {
  std::string out = "{\"status\":";
  append_json_string(out, status);
  return out.append("}");
}

json deleted_json(const std::string& project) { return {{"project", project}, {"deleted", true}}; }

json settings_json(const store::ProjectSettings& settings) {
  return {{"full_every", settings.full_every.value_or(0)}};
}

json subsets_json(const std::string& project, const SubsetsReport& report) {
  json shares = json::array();
  for (const auto& f : report.shares) shares.push_back(figures_json(f));
  json confidence = json::array();
  for (const auto& [target, f] : report.confidence) {
    json item = figures_json(f);
    item["confidence"] = target;
    if (report.confidence_reason) item["reason"] = *report.confidence_reason;
    confidence.push_back(std::move(item));
  }
  return {{"project", project},
          {"cycles", report.cycles},
          {"requested_cycles", report.requested_cycles},
          {"shares", std::move(shares)},
          {"confidence", std::move(confidence)}};
}

json cycle_json(const store::StoredCycle& c) {
  json answer = {{"project", c.project},
                 {"cycle", c.client_id},
                 {"tests", c.tests},
                 {"failures", c.failures},
                 {"model_version", c.model_version}};
  answer["evaluation"] = c.evaluation ? evaluation_json(*c.evaluation) : json(nullptr);
  return answer;
}

json cycle_results_json(const store::CycleResults& found) {
  json results = json::array();
  for (const auto& r : found.results) {
    results.push_back({{"test", r.test},
                       {"verdict", std::string(tcp::to_string(r.verdict))},
                       {"duration", r.duration},
                       {"flaky", r.flaky},
                       {"runs", r.runs}});
  }
  const auto& c = found.cycle;
  return {{"project", c.project},
          {"cycle", c.client_id},
          {"tests", c.tests},
          {"failures", c.failures},
          {"model_version", c.model_version},
          {"results_pruned", found.results_pruned},
          {"changed_files", found.changed_files},
          {"executed_order", found.executed_order},
          {"results", std::move(results)}};
}

std::string rank_json(const std::string& project, const RankResult& r) {
  // Written directly rather than through a json tree: a 100,000-test order would be 100,000 tree nodes and
  // as many string copies. Members in nlohmann's (sorted) order, so the bytes equal its dump of the same
  // object (tests/server/server_api_json_test.cpp compares them).
  std::size_t bytes = 256 + project.size();
  for (const auto& t : r.order) bytes += t.size() + 3;
  for (const auto& t : r.new_tests) bytes += t.size() + 3;
  if (r.shards)
    for (const auto& s : *r.shards)
      for (const auto& t : s.tests) bytes += t.size() + 3;
  std::string out;
  out.reserve(bytes);
  out += "{\"cycle\":";
  if (r.cycle) {
    append_json_string(out, *r.cycle);
  } else {
    out += "null";
  }
  if (r.full_every > 0) out.append(",\"full_every\":").append(std::to_string(r.full_every));
  if (r.full_run_reason) {
    out += ",\"full_run\":true,\"full_run_reason\":";
    append_json_string(out, *r.full_run_reason);
  }
  out.append(",\"model_version\":").append(std::to_string(r.model_version));
  out += ",\"new_tests\":";
  append_json_strings(out, r.new_tests);
  out += ",\"order\":";
  append_json_strings(out, r.order);
  out += ",\"project\":";
  append_json_string(out, project);
  if (r.selected) out.append(",\"selected\":").append(std::to_string(*r.selected));
  if (r.shards) {
    out += ",\"shards\":[";
    for (std::size_t k = 0; k < r.shards->size(); ++k) {
      const RankShard& s = (*r.shards)[k];
      if (k > 0) out += ',';
      // nlohmann's own number format for the double (shortest round-trip digits, its exponent style).
      out.append("{\"expected_seconds\":").append(json(s.expected_seconds).dump()).append(",\"tests\":");
      append_json_strings(out, s.tests);
      out += '}';
    }
    out += ']';
  }
  if (r.subset) out.append(",\"subset\":").append(subset_json(*r.subset).dump(-1, ' ', false, json::error_handler_t::replace));
  out.append(",\"unknown_tests\":").append(std::to_string(r.unknown_tests)).append("}");
  return out;
}

json projects_json(const std::vector<store::ProjectCounts>& projects) {
  json list = json::array();
  for (const auto& p : projects) list.push_back(counts_json(p));
  return {{"projects", std::move(list)}};
}

json summary_json(const store::ProjectSummary& summary) {
  json answer = counts_json(summary.counts);
  answer["evaluation"] = {{"cycles", summary.evaluation.cycles},
                          {"mean_apfd", optional_number(summary.evaluation.mean_apfd)},
                          {"mean_apfdc", optional_number(summary.evaluation.mean_apfdc)},
                          {"mean_nrpa", optional_number(summary.evaluation.mean_nrpa)},
                          {"mean_baseline_apfd", optional_number(summary.evaluation.mean_baseline_apfd)},
                          {"mean_baseline_apfdc", optional_number(summary.evaluation.mean_baseline_apfdc)},
                          {"mean_baseline_nrpa", optional_number(summary.evaluation.mean_baseline_nrpa)}};
  return answer;
}

json evaluations_json(const std::vector<store::CycleEvaluation>& rows) {
  json cycles = json::array();
  for (const auto& row : rows) {
    json item = {{"cycle", row.cycle}, {"tests", row.tests}, {"failures", row.failures}};
    item.update(evaluation_row_json(row.evaluation));
    cycles.push_back(std::move(item));
  }
  return {{"cycles", std::move(cycles)}};
}

std::string rank_text(const RankResult& r) {
  const std::size_t n = r.selected ? *r.selected : r.order.size();
  std::string text;
  for (std::size_t k = 0; k < n; ++k) {
    text += r.order[k];
    text += '\n';
  }
  return text;
}

}  // namespace qprio::server
