// ApiRoutes: the HTTP side of every qpriod route, matched once by the router: the request's method,
// query and body mapped to a typed request, the project service called, its result (or its error)
// mapped to a status and a body. No sockets here, so every endpoint is testable in-process; HttpApp
// only moves bytes between cpp-httplib and this.
// Thread-safe: handle() runs concurrently on every worker thread.
#pragma once

#include <httplib.h>

#include <string>
#include <string_view>

#include "server/runtime/metrics.h"
#include "server/service/project_service.h"
#include "server/http/router.h"

namespace qprio::server {

struct ApiResponse {
  int status = 200;
  std::string body;
  std::string content_type = "application/json";
};

class ApiRoutes {
 public:
  ApiRoutes(ProjectService& service, Metrics& metrics) : service_(service), metrics_(metrics) {}

  // Answers a matched route whose method the route allows. Never throws: refusals are 4xx error bodies,
  // a busy database 503, anything unexpected a logged 500. `body_padding`: zero bytes readable after the
  // body's end (BodyBuffer::kPadding lets the JSON reader read it in place).
  ApiResponse handle(const RouteMatch& route, std::string_view method, const httplib::Params& params,
                     std::string_view body, std::size_t body_padding = 0);

 private:
  ApiResponse dispatch(const RouteMatch& route, std::string_view method, const httplib::Params& params,
                       std::string_view body, std::size_t body_padding);

  ProjectService& service_;
  Metrics& metrics_;
};

}  // namespace qprio::server
