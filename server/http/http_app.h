// HttpApp: qpriod's HTTP front (cpp-httplib): routing with 404/405, bearer auth (or, for GETs and the
// dashboard's pages, its session cookie), body limits before the
// body is read, JSON error bodies, access log and request metrics, graceful stop.
// bind() and serve() are called from one thread; stop() may be called from any thread once serving.
#pragma once

#include <httplib.h>

#include <memory>
#include <optional>
#include <string_view>

#include "server/runtime/config.h"
#include "server/http/large_request_lane.h"
#include "server/runtime/metrics.h"
#include "server/http/router.h"
#include "server/http/api_routes.h"
#include "server/http/session.h"
#include "server/ui/ui_routes.h"

namespace qprio::server {

class HttpApp {
 public:
  HttpApp(const Config& config, ApiRoutes& routes, Metrics& metrics);
  HttpApp(const HttpApp&) = delete;
  HttpApp& operator=(const HttpApp&) = delete;

  // Binds the listening socket; returns the bound port (the kernel's choice when config.port is 0).
  // Throws std::runtime_error when the address cannot be bound.
  int bind();
  // Serves until stop(); returns after the requests in flight have been answered.
  void serve();
  // Stops accepting connections. Safe to call before serve() has started; idempotent.
  void stop();
  bool serving() const { return server_.is_running(); }

 private:
  httplib::Server::HandlerResponse before_body(const httplib::Request& req, httplib::Response& res);
  // `match` is the worker's RequestContext::match, passed because a large request runs on a lane thread.
  // `padding`: zero bytes readable after the body (BodyBuffer::kPadding for a body read here, else 0).
  void dispatch(const std::optional<RouteMatch>& match, const httplib::Request& req, httplib::Response& res,
                std::string_view body, std::size_t padding);
  // A request whose body has been read: on the lane when the body is large, else here (and the heap
  // bound after a large answer).
  void dispatch_read(const httplib::Request& req, httplib::Response& res, std::string_view body, std::size_t padding);
  // dispatch on the large-request lane, then the heap policy's bound.
  void dispatch_large(const std::optional<RouteMatch>& match, const httplib::Request& req, httplib::Response& res,
                      std::string_view body, std::size_t padding);
  // After a request that built or read a large body: free heap beyond --heap-retain-mib goes back to the kernel.
  void bound_free_heap();
  void read_body_and_dispatch(const httplib::Request& req, httplib::Response& res,
                              const httplib::ContentReader& reader);
  void access_log(const httplib::Request& req, const httplib::Response& res);
  // A valid dashboard session cookie (server/http/session.h) on the request.
  bool has_session(const httplib::Request& req) const;

  const Config& config_;
  ApiRoutes& routes_;
  Metrics& metrics_;
  SessionKeys sessions_;  // drawn per start: a restart ends every dashboard session
  UiRoutes ui_{config_, sessions_};
  LargeRequestLane lane_{config_.large_request_threads};  // outlives server_: its workers wait on the lane
  httplib::Server server_;
};

// Writes a JSON error body and its status.
void set_error(httplib::Response& res, int status, std::string_view code, std::string_view message);

}  // namespace qprio::server
