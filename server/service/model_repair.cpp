#include "server/service/model_repair.h"

#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "server/runtime/logging.h"
#include "core/tcp/byte_codec.h"
#include "core/tcp/test_history.h"
#include "server/service/model_mapping.h"
#include "server/store/store.h"

namespace qprio::server {

namespace {

std::unordered_map<std::string, std::string> stored_files(store::Store& store, std::string_view project) {
  std::unordered_map<std::string, std::string> files;
  auto state = store.load_project_state(project);
  if (!state) return files;
  for (const auto& record : state->histories) {
    try {
      tcp::TestHistory h = tcp::TestHistory::from_bytes(record.history);
      if (!h.file.empty()) files.emplace(record.test, std::move(h.file));
    } catch (const tcp::DecodeError&) {
      // This test's row is damaged as well: it is replayed without its file.
    }
  }
  return files;
}

}  // namespace

ProjectModelPtr repair_project_model(store::Store& store, std::string_view project, const std::string& reason) {
  // A bounded number of attempts: another repair (or a writer after one) may commit in between.
  for (int attempt = 0; attempt < 3; ++attempt) {
    // Stored results do not keep a test's `file` (its history does): read it from the stored histories
    // that still decode, so the replay reads each test's own file as the cycles did and the rebuilt
    // histories keep it. A test whose history row is unreadable too is replayed without one.
    const std::unordered_map<std::string, std::string> files = stored_files(store, project);
    tcp::Prioritizer prioritizer;
    // The last merged result and seq of every test replayed, for its history row.
    struct LastSeen {
      tcp::MergedResult result;
      std::uint64_t seq = 0;
    };
    std::unordered_map<std::string, LastSeen> last;
    std::vector<tcp::MergedResult> merged;
    std::uint64_t replayed = 0;
    const auto history = store.for_each_retained_cycle(project, [&](const store::CycleResults& cycle) {
      merged.clear();
      merged.reserve(cycle.results.size());
      for (const auto& r : cycle.results) {
        tcp::MergedResult m;
        m.test = r.test;
        m.verdict = r.verdict;
        m.flaky = r.flaky;
        m.attempts = r.runs;
        m.duration = r.duration;
        if (const auto file = files.find(r.test); file != files.end()) m.file = file->second;
        merged.push_back(m);
        last[r.test] = LastSeen{std::move(m), cycle.cycle.seq};
      }
      // With the cycle's changed files, so the change evidence is rebuilt as the cycles taught it.
      prioritizer.learn(merged, tcp::ChangeSet(cycle.changed_files));
      ++replayed;
    });
    if (!history) return nullptr;

    std::vector<tcp::MergedResult> latest;
    latest.reserve(last.size());
    for (const auto& [name, seen] : last) latest.push_back(seen.result);
    std::vector<store::TestHistoryRecord> records = history_records(prioritizer, latest);
    for (auto& record : records) record.last_seen_seq = last.at(record.test).seq;

    const std::uint64_t version = history->model_version + 1;
    const store::ModelRecord record = model_record(prioritizer, version);
    if (!store.replace_model_and_histories(project, history->model_version, record, records)) {
      // The stored model moved on meanwhile (a concurrent repair committed first): load that one.
      auto state = store.load_project_state(project);
      if (!state) return nullptr;
      try {
        return std::make_shared<const ProjectModel>(project_model_from(std::move(*state)));
      } catch (const tcp::DecodeError&) {
        continue;
      }
    }
    log_event(spdlog::level::warn, "project model rebuilt from stored results",
              {{"project", std::string(project)},
               {"error", reason},
               {"cycles_replayed", replayed},
               {"cycles_without_results", history->cycles_without_results},
               {"tests", records.size()},
               {"model_version", version}});
    // The rebuilt evidence and model are written whole (as of the newest cycle): nothing is pending.
    return std::make_shared<const ProjectModel>(
        ProjectModel{std::move(prioritizer), version, 0, record.model_blob.size(), 0, 0});
  }
  throw store::StoreError(store::StoreErrorKind::stale_version,
                          "project '" + std::string(project) + "': the model changed during three repairs in a row");
}

}  // namespace qprio::server
