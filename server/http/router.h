// Router: maps a request path to one of qpriod's routes (with its {project} parameter) and the methods
// that route accepts, so unknown paths get 404 and wrong methods 405. Immutable; thread-safe.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace qprio::server {

enum class RouteId {
  healthz,
  readyz,
  metrics,
  projects,
  project,
  cycles,
  cycle,
  prioritize,
  evaluation,
  taxi,
  // Dashboard reads (server/http/dashboard_routes.cpp).
  overview,
  next_order,
  model,
  series,
  detection,
  // Dashboard pages and assets (server/ui/ui_routes.cpp).
  ui_root,
  ui_projects,
  ui_project,
  ui_taxi,
  ui_login,
  ui_logout,
  ui_asset,
  tests,
  test,
  flaky,
  settings,  // GET/PUT .../settings
  subsets,   // GET .../subsets
};

// Whether the route's path holds a {project}.
constexpr bool route_names_project(RouteId id) noexcept {
  return id == RouteId::project || id == RouteId::cycles || id == RouteId::cycle || id == RouteId::prioritize ||
         id == RouteId::evaluation || id == RouteId::next_order || id == RouteId::model || id == RouteId::series ||
         id == RouteId::detection || id == RouteId::tests || id == RouteId::test ||
         id == RouteId::flaky || id == RouteId::settings || id == RouteId::subsets;
}

// Whether the route is a dashboard page or asset (HTML and friends, not JSON; see server/ui/ui_routes.h).
constexpr bool route_is_ui(RouteId id) noexcept {
  return id == RouteId::ui_root || id == RouteId::ui_projects || id == RouteId::ui_project || id == RouteId::ui_taxi ||
         id == RouteId::ui_login || id == RouteId::ui_logout || id == RouteId::ui_asset;
}

struct RouteMatch {
  RouteId id;
  std::string_view label;  // the route template, used in logs and metric labels
  std::string project;     // empty unless the route has {project}
  std::string cycle;       // empty unless the route has {cycle}; for ui_asset, the asset's name
  std::string test = {};   // empty unless the route has {test}
  bool get = false, post = false, del = false;  // methods the route answers (GET implies HEAD)
  bool put = false;

  bool allows(std::string_view method) const noexcept;
  std::string allow_header() const;
};

std::optional<RouteMatch> match_route(std::string_view path);

// Metric label for requests that matched no route, so unknown paths cannot blow up label cardinality.
inline constexpr std::string_view kUnmatchedRoute = "unmatched";

}  // namespace qprio::server
