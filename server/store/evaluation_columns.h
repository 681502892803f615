// The columns of an evaluation row as both backends read them back (the same text in both dialects):
// each backend's read_evaluation reads them in this order. A constant; safe from any thread.
#pragma once

#include <string_view>

namespace qprio::store {

// Table alias e; read_evaluation (cycle_row.h, postgres/pg_rows.h) reads them from a given first column.
inline constexpr std::string_view kEvaluationColumns =
    "e.apfd, e.apfdc, e.nrpa, e.source, e.first_failure_seconds, e.baseline, e.baseline_apfd, e.baseline_apfdc,"
    " e.baseline_nrpa, e.baseline_first_failure_seconds, e.change_moved_order";

}  // namespace qprio::store
