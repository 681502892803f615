// LearnedProject: one project trained and committed the way qpriod's ingest does it, without the HTTP
// layer: a live tcp::Prioritizer learns each cycle with its changed files, and the store commits the
// model_mapping rows of the result (results, histories, model) in one transaction, the change evidence
// as a checkpoint every `checkpoint_cycles` cycles that taught it (the cycles in between keep what they
// taught on their rows). What the model mapping and the model repair are checked against. One owner;
// the store may be shared. Also merged(), the builder of one merged result.
#pragma once

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "core/tcp/change_set.h"
#include "core/tcp/prioritizer.h"
#include "core/tcp/result.h"
#include "server/service/model_mapping.h"
#include "server/service/project_model.h"
#include "server/store/store.h"

namespace qprio::testing {

inline tcp::MergedResult merged(std::string test, tcp::Verdict verdict, double duration = 1.0, std::string file = {}) {
  tcp::MergedResult m;
  m.test = std::move(test);
  m.verdict = verdict;
  m.attempts = 1;
  m.duration = duration;
  m.file = std::move(file);
  return m;
}

class LearnedProject {
 public:
  LearnedProject(store::Store& store, std::string project,
                 std::uint32_t checkpoint_cycles = server::kEvidenceCheckpointCycles)
      : store_(store), project_(std::move(project)), checkpoint_cycles_(checkpoint_cycles) {}

  // Learns `cycle` (distinct names) that ran on `changed_files` and commits it as cycle "c<version>".
  // Throws std::logic_error when the store does not commit it.
  void commit(const std::vector<tcp::MergedResult>& cycle, const std::vector<std::string>& changed_files = {}) {
    const tcp::ChangeSet changes(changed_files);
    store::NewCycle row;
    row.project = project_;
    row.client_id = "c";
    row.client_id.append(std::to_string(version_ + 1));
    row.content_hash = "hash-" + row.client_id;
    row.changed_files.assign(changes.files().begin(), changes.files().end());
    std::vector<tcp::Prioritizer::TestId> ids;
    for (const auto& m : cycle) ids.push_back(prioritizer_.id_of(m.test));
    for (std::size_t k = 0; k < cycle.size(); ++k) {
      const auto& m = cycle[k];
      const tcp::TestHistory* before = prioritizer_.history_at(ids[k]);
      row.results.push_back({m.test, m.verdict, m.duration, m.flaky, std::max<std::uint32_t>(m.attempts, 1),
                             before != nullptr ? before->runs : 0});
      if (tcp::is_failure(m.verdict)) ++row.failures;
    }
    row.tests = static_cast<std::uint32_t>(cycle.size());
    prioritizer_.learn(cycle, ids, changes);
    row.histories = server::history_records(prioritizer_, cycle);
    const bool taught = !changes.keys().empty();
    const bool checkpoint = taught && evidence_pending_ + 1 >= checkpoint_cycles_;
    evidence_pending_ = checkpoint ? 0 : evidence_pending_ + (taught ? 1 : 0);
    row.model = server::model_record(prioritizer_, version_ + 1, checkpoint);
    if (!row.changed_files.empty()) {
      for (const auto& m : cycle)
        if (m.real_failure()) row.change_failures.push_back(prioritizer_.id_of(m.test));
    }
    row.base_model_version = version_;
    if (!store_.commit_cycle(row).committed) throw std::logic_error("cycle " + row.client_id + " was not committed");
    ++version_;
  }

  const tcp::Prioritizer& prioritizer() const noexcept { return prioritizer_; }
  std::uint64_t version() const noexcept { return version_; }
  // Cycles that taught the evidence since its last stored checkpoint.
  std::uint32_t evidence_pending() const noexcept { return evidence_pending_; }

 private:
  store::Store& store_;
  std::string project_;
  std::uint32_t checkpoint_cycles_;
  tcp::Prioritizer prioritizer_;
  std::uint64_t version_ = 0;
  std::uint32_t evidence_pending_ = 0;
};

}  // namespace qprio::testing
