#include "server/service/model_mapping.h"

#include <nlohmann/json.hpp>

#include <string>
#include <utility>

namespace qprio::server {

ProjectModel project_model_from(store::ProjectState state) {
  std::uint64_t version = 0;
  tcp::AgentModel model = tcp::AgentModel::fresh(tcp::AgentConfig{});
  std::size_t checkpoint_bytes = 0, delta_bytes = 0;
  std::uint32_t deltas = 0;
  if (state.model) {
    version = state.model->version;
    model = tcp::AgentModel::from_bytes(state.model->model_blob);
    checkpoint_bytes = state.model->model_blob.size();
    // Each cycle after the checkpoint, in order, one model version after the last: a gap, a missing
    // delta or versions that do not meet the model row's are damage, repaired like a bad blob.
    std::uint64_t at = state.model->checkpoint_version;
    for (const auto& entry : state.model_log) {
      if (entry.delta.empty() || entry.model_version != at + 1)
        throw tcp::DecodeError(tcp::DecodeError::Kind::corrupt,
                               "model delta of cycle " + std::to_string(entry.seq) +
                                   (entry.delta.empty() ? " is missing" : " is out of sequence"));
      model.apply_delta(entry.delta);
      at = entry.model_version;
      delta_bytes += entry.delta.size();
      ++deltas;
    }
    if (at != version)
      throw tcp::DecodeError(tcp::DecodeError::Kind::corrupt,
                             "model deltas end at version " + std::to_string(at) + ", the model row is at " +
                                 std::to_string(version));
  }
  std::vector<std::pair<std::string, tcp::TestHistory>> histories;
  histories.reserve(state.histories.size());
  for (auto& record : state.histories) {
    histories.emplace_back(std::move(record.test), tcp::TestHistory::from_bytes(record.history));
  }
  // No stored evidence (no checkpoint yet, or a model from before schema 8): none learned before the log.
  tcp::ChangeEvidence evidence;
  if (state.model && !state.model->change_evidence.empty())
    evidence = tcp::ChangeEvidence::from_bytes(state.model->change_evidence);
  // The cycles after the checkpoint, learned again as the live prioritizer learned them (learn reads only
  // the change and the failing ids, which the restored prioritizer gives the same tests: model_id order).
  std::uint32_t pending = 0;
  for (const auto& entry : state.change_log) {
    const tcp::ChangeSet changes(entry.changed_files);
    if (changes.keys().empty()) continue;
    evidence.learn(changes, entry.failures);
    ++pending;
  }
  return ProjectModel{
      tcp::Prioritizer::restore(std::move(model), std::move(histories), state.cycles_seen, std::move(evidence)), version,
      pending, checkpoint_bytes, delta_bytes, deltas};
}

store::ModelRecord model_record(const tcp::Prioritizer& prioritizer, std::uint64_t version, bool evidence,
                                bool whole_model) {
  store::ModelRecord record;
  record.version = version;
  if (whole_model) record.model_blob = prioritizer.model().to_bytes();
  record.hyperparameters = hyperparameters_text(prioritizer.config());
  record.cycles_seen = prioritizer.cycles_seen();
  if (evidence && !prioritizer.change_evidence().empty()) record.change_evidence = prioritizer.change_evidence().to_bytes();
  return record;
}

std::vector<store::TestHistoryRecord> history_records(const tcp::Prioritizer& prioritizer,
                                                      std::span<const tcp::MergedResult> cycle) {
  std::vector<store::TestHistoryRecord> records;
  records.reserve(cycle.size());
  for (const auto& m : cycle) {
    store::TestHistoryRecord record;
    record.test = m.test;
    const tcp::Prioritizer::TestId id = prioritizer.id_of(m.test);
    const tcp::TestHistory* h = prioritizer.history_at(id);  // one lookup for the blob, the duration and the id
    if (id != tcp::Prioritizer::kUnknownTest) record.model_id = id;
    if (h != nullptr) {
      record.history = h->to_bytes();
      record.runs = h->runs;
      if (h->known()) record.last_verdict = h->last_failed() ? tcp::Verdict::failed : tcp::Verdict::passed;
    } else {
      record.history = tcp::TestHistory{}.to_bytes();
    }
    if (!record.last_verdict && m.verdict == tcp::Verdict::skipped) record.last_verdict = tcp::Verdict::skipped;
    record.expected_duration = prioritizer.expected_duration(h);
    records.push_back(std::move(record));
  }
  return records;
}

std::string hyperparameters_text(const tcp::AgentConfig& c) {
  return nlohmann::json{{"min_failing_cycles", c.min_failing_cycles},
                        {"evidence_z", c.evidence_z},
                        {"recency_horizon", c.recency_horizon},
                        {"choose_rule", c.choose_rule},
                        {"max_pairs", c.max_pairs},
                        {"seed", c.seed}}
      .dump();
}

}  // namespace qprio::server
