// RequestContext: what a worker thread knows about the request it is serving — the route the router
// matched (once, before the body is read), the start time and the project for the access log.
// thread_local because httplib runs one request at a time per worker thread from its pre-routing hook
// to its logger callback, and neither gets user data; reset by the pre-routing hook of every request.
#pragma once

#include <chrono>
#include <optional>
#include <string>
#include <string_view>

#include "server/http/router.h"

namespace qprio::server {

struct RequestContext {
  std::chrono::steady_clock::time_point start{};
  std::string_view route;  // points at a static route label
  std::string project;
  std::optional<RouteMatch> match;  // the matched route with an allowed method; empty when refused
  bool active = false;
};

RequestContext& current_request() noexcept;

}  // namespace qprio::server
