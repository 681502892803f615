#include "server/store/cycle_commit.h"

#include "server/store/cycle_validation.h"
#include "server/store/file_list.h"
#include "server/store/store_error.h"

namespace qprio::store {

CycleColumns prepare_cycle_columns(const NewCycle& cycle) {
  validate_new_cycle(cycle);
  CycleColumns columns;
  columns.changed_files = file_list_column(cycle.changed_files, "changed files of cycle '" + cycle.client_id + "'");
  columns.change_failures = id_list_column(cycle.change_failures, columns.changed_files.has_value());
  columns.executed_order = file_list_column(cycle.executed_order, "executed order of cycle '" + cycle.client_id + "'");
  return columns;
}

void check_model_version(const NewCycle& cycle, std::uint64_t committed_version) {
  if (!cycle.base_model_version || *cycle.base_model_version == committed_version) return;
  throw StoreError(StoreErrorKind::stale_version, "project '" + cycle.project + "': the model was trained from version " +
                                                      std::to_string(*cycle.base_model_version) + " but version " +
                                                      std::to_string(committed_version) + " is committed");
}

CommitOutcome committed_outcome(const NewCycle& cycle, std::uint64_t seq, std::int64_t created_at_ms) {
  CommitOutcome outcome;
  outcome.committed = true;
  outcome.cycle.project = cycle.project;
  outcome.cycle.client_id = cycle.client_id;
  outcome.cycle.seq = seq;
  outcome.cycle.content_hash = cycle.content_hash;
  outcome.cycle.tests = cycle.tests;
  outcome.cycle.failures = cycle.failures;
  outcome.cycle.model_version = cycle.model.version;
  outcome.cycle.evaluation = cycle.evaluation;
  outcome.cycle.created_at_ms = created_at_ms;
  return outcome;
}

}  // namespace qprio::store
