#include "server/http/dashboard_routes.h"

#include "server/http/api_error.h"
#include "server/http/api_json.h"
#include "server/http/query_params.h"

namespace qprio::server {

using nlohmann::json;

json dashboard_answer(ProjectService& service, const RouteMatch& route, const httplib::Params& params) {
  const std::string& project = route.project;
  switch (route.id) {
    case RouteId::overview:
      return overview_json(service.overview(kOverviewFailingCycles), kOverviewFailingCycles);
    case RouteId::next_order: {
      const std::size_t limit = parse_count_param(params, "limit", kDefaultNextLimit, 1, kMaxNextLimit);
      return next_order_json(project, service.next_order(project, limit));
    }
    case RouteId::model:
      return model_json(project, service.model_info(project));
    case RouteId::series: {
      const std::size_t limit = parse_count_param(params, "limit", kDefaultSeriesLimit, 1, kMaxSeriesLimit);
      return series_json(service.series(project, limit));
    }
    case RouteId::detection: {
      const std::size_t cycles = parse_count_param(params, "cycles", kDefaultDetectionCycles, 1, kMaxDetectionCycles);
      return detection_json(service.detection_curve(project, cycles, kDetectionSteps));
    }
    default:
      break;
  }
  throw ApiError(404, std::string(error_code::not_found), "no such route");
}

}  // namespace qprio::server
