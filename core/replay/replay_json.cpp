#include "core/replay/replay_json.h"

#include <optional>
#include <string>

namespace qprio::replay {

namespace {

nlohmann::json value_or_null(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); }

nlohmann::json timing(const TimingSummary& t) { return {{"median", t.median}, {"p99", t.p99}}; }

}  // namespace

nlohmann::json summary_to_json(const ReplaySummary& s) {
  nlohmann::json out = {
      {"cycles", s.cycles},
      {"cycles_with_failures", s.cycles_with_failures},
      {"tests", s.tests},
      {"rows", s.rows},
      {"merged_rows", s.merged_rows},
      {"seconds", s.seconds},
      {"train_ms_per_cycle", timing(s.train_ms_per_cycle)},
      {"rank_ms_per_cycle", timing(s.rank_ms_per_cycle)},
      {"cycles_with_changes", s.cycles_with_changes},
  };
  for (Ranker r : kRankers) {
    const tcp::MetricMeans& m = s.of(r);
    out[std::string(to_string(r))] = {{"apfd", value_or_null(m.apfd())},
                                      {"apfdc", value_or_null(m.apfdc())},
                                      {"nrpa", value_or_null(m.nrpa())},
                                      {"nrpa6", value_or_null(m.nrpa6())}};
    nlohmann::json recall = nlohmann::json::object();
    for (std::size_t k = 0; k < kRecallPoints; ++k)
      recall[recall_point_name(k)] = s.cycles_with_failures > 0 ? nlohmann::json(s.recall[static_cast<std::size_t>(r)][k])
                                                                : nlohmann::json(nullptr);
    out[std::string(to_string(r))]["recall_at"] = std::move(recall);
  }
  return out;
}

nlohmann::json cycle_to_json(const CycleRecord& c) {
  nlohmann::json out = {{"cycle", c.cycle},       {"index", c.index},     {"rows", c.rows},
                        {"tests", c.tests},       {"failures", c.failures}, {"rank_ms", c.rank_ms},
                        {"train_ms", c.train_ms}};
  for (Ranker r : kRankers) {
    const tcp::CycleScores& s = c.scores[static_cast<std::size_t>(r)];
    const nlohmann::json nrpa6 = c.tests >= 6 ? value_or_null(s.nrpa) : nlohmann::json(nullptr);
    out[std::string(to_string(r))] = {{"apfd", value_or_null(s.apfd)},
                                      {"apfdc", value_or_null(s.apfdc)},
                                      {"nrpa", value_or_null(s.nrpa)},
                                      {"nrpa6", nrpa6}};
  }
  return out;
}

}  // namespace qprio::replay
