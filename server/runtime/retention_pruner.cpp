#include "server/runtime/retention_pruner.h"

#include <exception>
#include <utility>
#include <vector>

#include "server/runtime/logging.h"
#include "server/store/store.h"

namespace qprio::server {

RetentionPruner::RetentionPruner(store::Store& store, Metrics& metrics, RetentionOptions options)
    : store_(store), metrics_(metrics), options_(options), thread_([this] { run(); }) {}

RetentionPruner::~RetentionPruner() { stop(); }

void RetentionPruner::notify(std::string_view project) {
  {
    std::lock_guard lock(mutex_);
    pending_.emplace(project);
  }
  wake_.notify_one();
}

void RetentionPruner::forget(std::string_view project) {
  std::lock_guard lock(mutex_);
  forgotten_.emplace(project);
}

bool RetentionPruner::take_forgotten(const std::string& project) {
  std::lock_guard lock(mutex_);
  return forgotten_.erase(project) > 0;
}

void RetentionPruner::stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_one();
  if (thread_.joinable()) thread_.join();
}

void RetentionPruner::run() {
  while (true) {
    std::set<std::string> projects;
    bool all = false;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || all_pending_ || !pending_.empty(); });
      if (stopping_) return;
      all = std::exchange(all_pending_, false);
      projects.swap(pending_);
    }
    if (all) {
      try {
        for (auto& name : store_.project_names()) projects.insert(std::move(name));
      } catch (const std::exception& e) {
        log_event(spdlog::level::warn, "retention cannot list projects", {{"error", e.what()}});
        std::unique_lock lock(mutex_);
        all_pending_ = true;
        wake_.wait_for(lock, options_.retry_after, [&] { return stopping_; });
        continue;
      }
    }
    std::vector<std::string> failed;
    for (const auto& project : projects) {
      {
        std::lock_guard lock(mutex_);
        if (stopping_) return;
      }
      if (!prune(project, all)) failed.push_back(project);
    }
    if (!failed.empty()) {
      std::unique_lock lock(mutex_);
      pending_.insert(failed.begin(), failed.end());
      wake_.wait_for(lock, options_.retry_after, [&] { return stopping_; });
    }
  }
}

bool RetentionPruner::prune(const std::string& project, bool at_start) {
  Progress& progress = progress_[project];
  std::uint64_t rows = 0;
  std::uint64_t cycles = 0;
  try {
    while (true) {
      if (take_forgotten(project)) progress = Progress{};
      store::PruneStep step = store_.prune_results(project, options_.retain_cycles, progress.through_seq,
                                                   options_.rows_per_step, options_.cycles_per_step);
      if (step.project_id == 0) {  // deleted meanwhile
        progress_.erase(project);
        break;
      }
      rows += step.rows;
      cycles += step.cycles;
      metrics_.record_pruned(step.rows, step.cycles);
      if (step.project_id != progress.project_id) {
        // A project deleted and created again under the same name: its seqs start over (whatever the
        // step removed was older than the newest N cycles of the new project too).
        const bool first = progress.project_id == 0 && progress.through_seq == 0;
        progress = Progress{step.project_id, 0};
        if (!first) continue;
      }
      progress.through_seq = step.through_seq;
      if (step.done) break;
      std::unique_lock lock(mutex_);
      if (wake_.wait_for(lock, options_.pause, [&] { return stopping_; })) break;
    }
  } catch (const std::exception& e) {
    log_event(spdlog::level::warn, "retention step failed", {{"project", project}, {"error", e.what()}});
    return false;
  }
  if (rows > 0) {
    // The start-up pass may remove a backlog (worth a line); afterwards each cycle pushes one out.
    log_event(at_start ? spdlog::level::info : spdlog::level::debug, "pruned old results",
              {{"project", project}, {"rows", rows}, {"cycles", cycles}, {"retain_cycles", options_.retain_cycles}});
  }
  return true;
}

}  // namespace qprio::server
