// A project's lines as the project list, its summary and the dashboard's overview show them, once for
// both backends: the SQL of its counts and of its evaluation means (the same text on SQLite and
// PostgreSQL, spelled per SqlDialect), and the overview's means and trend over its newest failing
// cycles, computed from the rows either backend read. Pure functions; safe from any thread.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "server/store/records.h"
#include "server/store/sql_dialect.h"

namespace qprio::store {

// A project's counts (table alias p), in the order each backend's read_counts reads them: name,
// cycles, tests, failures, model version, the newest cycle's client id (NULL without cycles).
inline constexpr std::string_view kCountsColumns =
    "p.name,"
    " (SELECT count(*) FROM cycles c WHERE c.project_id = p.id),"
    " (SELECT count(*) FROM tests t WHERE t.project_id = p.id),"
    " (SELECT COALESCE(sum(c.failures), 0) FROM cycles c WHERE c.project_id = p.id),"
    " COALESCE((SELECT m.version FROM models m WHERE m.project_id = p.id), 0),"
    " (SELECT c.client_id FROM cycles c WHERE c.project_id = p.id ORDER BY c.seq DESC LIMIT 1)";
inline constexpr int kCountsColumnCount = 6;

// Every project's counts, by name.
std::string list_projects_sql(SqlDialect dialect);
// The counts of the project named ?1, then its id (column kCountsColumnCount).
std::string project_counts_sql(SqlDialect dialect);
// Project ?1's evaluated cycles: their count, then the means of apfd, apfdc, nrpa and the baseline's three.
std::string evaluation_means_sql(SqlDialect dialect);
// Every project's counts, then its newest cycle's created_at (NULL without cycles) and its id, by name.
std::string overview_projects_sql(SqlDialect dialect);
// apfdc and baseline_apfdc of project ?1's newest ?2 failing evaluated cycles, newest first.
std::string failing_window_sql(SqlDialect dialect);

// One failing cycle of the overview's window as read.
struct FailingCycleScores {
  std::optional<double> apfdc;
  std::optional<double> baseline_apfdc;
};

// Fills `overview`'s window fields (failing_cycles, the two means, the trend oldest first) from the
// window's cycles, newest first as failing_window_sql reads them.
void summarise_failing_window(ProjectOverview& overview, std::span<const FailingCycleScores> newest_first);

}  // namespace qprio::store
