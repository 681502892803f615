#include "server/store/cycle_validation.h"

#include <cmath>
#include <string>

#include "server/store/store_error.h"

namespace qprio::store {

namespace {

[[noreturn]] void invalid(const std::string& message) { throw StoreError(StoreErrorKind::invalid_argument, message); }

// SQLite stores NaN as NULL and accepts infinity in REAL columns, and PostgreSQL's float8 holds both
// (NaN passes its >= 0 checks), so the CHECK constraints cannot see them: they are refused here, before
// the transaction starts.
void require_finite(double value, std::string_view what, std::string_view test) {
  if (!std::isfinite(value)) invalid(std::string(what) + " of test '" + std::string(test) + "' is not finite");
}

void require_metric(const std::optional<double>& value, std::string_view name) {
  if (value && !std::isfinite(*value)) invalid("evaluation " + std::string(name) + " is not finite");
}

}  // namespace

void validate_new_cycle(const NewCycle& cycle) {
  if (cycle.project.empty()) invalid("project name is empty");
  if (cycle.client_id.empty()) invalid("cycle id is empty");
  if (cycle.revision && (cycle.revision->empty() || cycle.revision->size() > 256))
    invalid("revision of cycle '" + cycle.client_id + "' must be 1 to 256 bytes");
  std::uint32_t failing = 0;
  for (const auto& r : cycle.results) {
    require_finite(r.duration, "duration", r.test);
    if (tcp::is_failure(r.verdict)) ++failing;
  }
  // The project summary's failure count sums this column, so it must agree with the results.
  if (failing != cycle.failures) {
    invalid("cycle '" + cycle.client_id + "' declares " + std::to_string(cycle.failures) + " failures but its results hold " +
            std::to_string(failing));
  }
  for (const auto& f : cycle.histories) require_finite(f.expected_duration, "expected duration", f.test);
  require_metric(cycle.evaluation.apfd, "apfd");
  require_metric(cycle.evaluation.apfdc, "apfdc");
  require_metric(cycle.evaluation.nrpa, "nrpa");
  require_metric(cycle.evaluation.first_failure_seconds, "first_failure_seconds");
  if (const auto& b = cycle.evaluation.baseline) {
    if (b->name.empty()) invalid("evaluation baseline has no name");
    require_metric(b->scores.apfd, "baseline_apfd");
    require_metric(b->scores.apfdc, "baseline_apfdc");
    require_metric(b->scores.nrpa, "baseline_nrpa");
    require_metric(b->scores.first_failure_seconds, "baseline_first_failure_seconds");
  }
  if (const auto& d = cycle.evaluation.detection) {
    if (!std::isfinite(d->cycle_seconds) || d->cycle_seconds < 0) invalid("detection cycle_seconds is not finite and >= 0");
    for (const auto* shares : {&d->qprio, &d->baseline, &d->optimal}) {
      for (double x : *shares) {
        if (!std::isfinite(x) || x < 0 || x > 1) invalid("detection share outside [0, 1]");
      }
    }
  }
}


}  // namespace qprio::store
