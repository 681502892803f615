// Dashboard read endpoints (/api/v1/overview and /api/v1/projects/{project}/next|model|series|detection):
// query -> validated limits -> ProjectService -> JSON. Called by ApiRoutes for those routes, so they get the
// same auth, error mapping and logging as every /api/v1 route. Stateless; thread-safe.
#pragma once

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "server/service/project_service.h"
#include "server/http/router.h"

namespace qprio::server {

inline constexpr std::size_t kDefaultSeriesLimit = 1000;
inline constexpr std::size_t kMaxSeriesLimit = 10000;
inline constexpr std::size_t kDefaultDetectionCycles = 50;
inline constexpr std::size_t kMaxDetectionCycles = 1000;
inline constexpr std::size_t kDetectionSteps = 100;
inline constexpr std::size_t kDefaultNextLimit = 50;
inline constexpr std::size_t kMaxNextLimit = 1000;
// The project list's APFDc means cover each project's newest failing cycles, this many.
inline constexpr std::size_t kOverviewFailingCycles = 100;

// The answer body of a dashboard route (route.id one of overview, next_order, model, series, detection).
// Throws ApiError (400 naming the parameter, 404 for an unknown project).
nlohmann::json dashboard_answer(ProjectService& service, const RouteMatch& route, const httplib::Params& params);

}  // namespace qprio::server
