#include "server/http/api_routes.h"

#include <utility>
#include <vector>

#include "core/taxi/taxi_benchmark.h"
#include "core/tcp/byte_codec.h"
#include "server/http/api_error.h"
#include "server/http/api_json.h"
#include "server/http/api_requests.h"
#include "server/http/dashboard_routes.h"
#include "server/http/json_input.h"
#include "server/http/test_views_http.h"
#include "server/runtime/heap_policy.h"
#include "server/runtime/logging.h"
#include "server/service/service_error.h"
#include "server/service/validation.h"
#include "server/store/store_error.h"

namespace qprio::server {

namespace {

using nlohmann::json;

ApiResponse json_response(int status, const json& body) {
  return {status, body.dump(-1, ' ', false, json::error_handler_t::replace), "application/json"};
}

ApiResponse error_response(int status, std::string_view code, std::string_view message) {
  return {status, error_body(code, message), "application/json"};
}

taxi::TaxiReport run_taxi(std::string_view method, const httplib::Params& params, std::string_view body) {
  taxi::TaxiParamsResult parsed;
  if (method == "POST") {
    const bool empty = body.find_first_not_of(" \t\r\n") == std::string_view::npos;
    parsed = taxi::parse_taxi_params(empty ? json::object() : parse_json_body(body));
  } else {
    const std::vector<std::pair<std::string, std::string>> pairs(params.begin(), params.end());
    parsed = taxi::parse_taxi_params(pairs);
  }
  if (!parsed.ok()) throw bad_request(parsed.error->message());
  return taxi::run_taxi_benchmark(parsed.params);
}

}  // namespace

ApiResponse ApiRoutes::handle(const RouteMatch& route, std::string_view method, const httplib::Params& params,
                              std::string_view body, std::size_t body_padding) {
  try {
    return dispatch(route, method, params, body, body_padding);
  } catch (const ApiError& e) {
    return error_response(e.status(), e.code(), e.what());
  } catch (const ServiceError& e) {
    const ApiError refusal = api_error_of(e);
    return error_response(refusal.status(), refusal.code(), refusal.what());
  } catch (const store::StoreError& e) {
    log_event(spdlog::level::err, "store error",
              {{"route", route.label},
               {"project", route.project},
               {"kind", std::string(store::to_string(e.kind()))},
               {"error", e.what()}});
    if (e.kind() == store::StoreErrorKind::busy || e.kind() == store::StoreErrorKind::stale_version) {
      // Both are transient: the next attempt sees a free database / the model now committed.
      return error_response(503, error_code::not_ready, "the database is busy; retry");
    }
    if (e.kind() == store::StoreErrorKind::unavailable) {
      // The database server is down or unreachable; the store reconnects by itself when it is back.
      return error_response(503, error_code::not_ready, "the database does not answer; retry");
    }
    return error_response(500, error_code::internal_error, "database error; see the daemon log");
  } catch (const tcp::DecodeError& e) {
    log_event(spdlog::level::err, "stored model cannot be decoded",
              {{"route", route.label}, {"project", route.project}, {"error", e.what()}});
    return error_response(500, error_code::internal_error, "the stored model cannot be read; see the daemon log");
  } catch (const std::exception& e) {
    log_event(spdlog::level::err, "request failed",
              {{"method", method}, {"route", route.label}, {"project", route.project}, {"error", e.what()}});
    return error_response(500, error_code::internal_error, "internal error; see the daemon log");
  }
}

ApiResponse ApiRoutes::dispatch(const RouteMatch& route, std::string_view method, const httplib::Params& params,
                                std::string_view body, std::size_t body_padding) {
  // The project name is the first thing checked, before the body or the query is looked at.
  if (route_names_project(route.id)) require_project_name(route.project);
  const std::string& project = route.project;
  switch (route.id) {
    case RouteId::healthz:
      return {200, status_json("ok"), "application/json"};
    case RouteId::readyz:
      if (service_.ready()) return {200, status_json("ready"), "application/json"};
      return error_response(503, error_code::not_ready, "the database does not answer");
    case RouteId::metrics:
      return {200, metrics_.render(service_.database_bytes(), service_.cache_stats(), free_heap_bytes()),
              "text/plain; version=0.0.4; charset=utf-8"};
    case RouteId::cycles: {
      const IngestResult result = service_.ingest_cycle(project, parse_cycle_body(body, body_padding));
      if (result.created) metrics_.record_cycle(result.train_seconds);
      return json_response(result.created ? 201 : 200, cycle_json(result.cycle));
    }
    case RouteId::cycle:
      return json_response(200, cycle_results_json(service_.cycle(project, route.cycle)));
    case RouteId::prioritize: {
      if (method == "POST") {
        return {200, rank_json(project, service_.rank(project, parse_prioritize_body(body, body_padding))), "application/json"};
      }
      const PrioritizeGet get = parse_prioritize_query(params);
      const RankResult result = service_.rank_recent(project, get.query);
      if (get.format == PrioritizeResponseFormat::text) return {200, rank_text(result), "text/plain; charset=utf-8"};
      return {200, rank_json(project, result), "application/json"};
    }
    case RouteId::projects:
      return json_response(200, projects_json(service_.projects()));
    case RouteId::project:
      if (method == "DELETE") {
        service_.delete_project(project);
        return json_response(200, deleted_json(project));
      }
      return json_response(200, summary_json(service_.summary(project)));
    case RouteId::evaluation:
      return json_response(200, evaluations_json(service_.evaluations(project, parse_evaluation_limit(params))));
    case RouteId::tests: {
      const TestsQuery query = parse_tests_query(params);
      return {200, tests_json(project, query, service_.tests(project, query)), "application/json"};
    }
    case RouteId::test:
      return {200, test_detail_json(project, service_.test(project, route.test)), "application/json"};
    case RouteId::flaky: {
      const std::size_t window = parse_flaky_window(params);
      return {200, flaky_json(project, window, service_.flaky(project, window)), "application/json"};
    }
    case RouteId::settings:
      if (method == "PUT") {
        return json_response(200, settings_json(service_.save_settings(project, parse_settings_body(body))));
      }
      return json_response(200, settings_json(service_.settings(project)));
    case RouteId::subsets:
      return json_response(200, subsets_json(project, service_.subsets(project, parse_subsets_query(params))));
    case RouteId::taxi:
      return json_response(200, taxi::to_json(run_taxi(method, params, body)));
    case RouteId::overview:
    case RouteId::next_order:
    case RouteId::model:
    case RouteId::series:
    case RouteId::detection:
      return json_response(200, dashboard_answer(service_, route, params));
    case RouteId::ui_root:
    case RouteId::ui_projects:
    case RouteId::ui_project:
    case RouteId::ui_taxi:
    case RouteId::ui_login:
    case RouteId::ui_logout:
    case RouteId::ui_asset:
      break;  // pages are served by UiRoutes (HttpApp hands them there), never as API answers
  }
  return error_response(404, error_code::not_found, "no such route");
}

}  // namespace qprio::server
