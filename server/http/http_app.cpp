#include "server/http/http_app.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "server/http/api_error.h"
#include "server/http/auth.h"
#include "server/http/body_buffer.h"
#include "server/runtime/heap_policy.h"
#include "server/runtime/logging.h"
#include "server/http/request_context.h"

namespace qprio::server {

namespace {

constexpr const char* kJson = "application/json";

bool is_api_path(std::string_view path) { return path.rfind("/api/v1/", 0) == 0 || path == "/api/v1"; }
// The dashboard's paths, matched or not: their answers (404s included) carry the UI's security headers.
bool is_ui_path(std::string_view path) { return path == "/" || path == "/ui" || path.rfind("/ui/", 0) == 0; }

std::string_view default_code(int status) {
  switch (status) {
    case 400: return error_code::invalid_request;
    case 401: return error_code::unauthorized;
    case 404: return error_code::not_found;
    case 405: return error_code::method_not_allowed;
    case 409: return error_code::cycle_conflict;
    case 413: return error_code::payload_too_large;
    case 503: return error_code::not_ready;
    default: return status >= 500 ? error_code::internal_error : error_code::invalid_request;
  }
}

// Accept-Encoding without "br": Debian's cpp-httplib (0.11) compresses with brotli at its slowest quality
// (11) whenever a client accepts it, which took 2 s for the 200 KB of Chart.js and 4 s for a 2,000-test
// JSON answer on this machine; gzip (chosen next) takes 40 ms for the same bytes at a similar size.
std::string without_brotli(std::string_view accepted) {
  std::string out;
  while (!accepted.empty()) {
    const auto comma = accepted.find(',');
    std::string_view item = accepted.substr(0, comma);
    accepted = comma == std::string_view::npos ? std::string_view{} : accepted.substr(comma + 1);
    while (!item.empty() && item.front() == ' ') item.remove_prefix(1);
    const std::string_view coding = item.substr(0, item.find(';'));
    if (coding == "br" || item.empty()) continue;
    if (!out.empty()) out += ", ";
    out += item;
  }
  return out;
}

}  // namespace

void set_error(httplib::Response& res, int status, std::string_view code, std::string_view message) {
  res.status = status;
  res.set_content(error_body(code, message), kJson);
}

HttpApp::HttpApp(const Config& config, ApiRoutes& routes, Metrics& metrics)
    : config_(config), routes_(routes), metrics_(metrics) {
  // httplib owns the queue it gets from this factory (it wraps the pointer in a unique_ptr).
  const int threads = config_.threads;
  server_.new_task_queue = [threads] { return new httplib::ThreadPool(static_cast<std::size_t>(threads)); };
  server_.set_payload_max_length(config_.max_body_bytes);
  server_.set_read_timeout(config_.read_timeout_seconds, 0);
  server_.set_write_timeout(config_.write_timeout_seconds, 0);
  // Idle keep-alive connections each hold a worker; keep them short so they cannot starve new clients
  // or delay a graceful stop for long.
  server_.set_keep_alive_timeout(2);
  server_.set_keep_alive_max_count(1000);
  server_.set_tcp_nodelay(true);

  server_.set_pre_routing_handler(
      [this](const httplib::Request& req, httplib::Response& res) { return before_body(req, res); });
  server_.set_expect_100_continue_handler([this](const httplib::Request& req, httplib::Response& res) {
    // The client waits for our go-ahead before sending the body: refuse early what would be refused.
    // httplib runs the pre-routing hook again afterwards, so such a request is matched twice; that is
    // deliberate: a "checked already" mark that outlived a dropped connection could let the next
    // request on this worker skip authentication.
    if (before_body(req, res) == httplib::Server::HandlerResponse::Handled) return res.status;
    return 100;
  });
  auto plain = [this](const httplib::Request& req, httplib::Response& res) { dispatch_read(req, res, req.body, 0); };
  auto with_reader = [this](const httplib::Request& req, httplib::Response& res,
                            const httplib::ContentReader& reader) { read_body_and_dispatch(req, res, reader); };
  server_.Get(".*", plain);
  server_.Post(".*", with_reader);
  server_.Post(".*", plain);
  server_.Delete(".*", plain);
  server_.Put(".*", plain);  // PUT .../settings: a small JSON body
  server_.set_exception_handler([](const httplib::Request& req, httplib::Response& res, std::exception_ptr ep) {
    std::string what = "unknown exception";
    try {
      if (ep) std::rethrow_exception(ep);
    } catch (const std::exception& e) {
      what = e.what();
    } catch (...) {
    }
    log_event(spdlog::level::err, "unhandled exception", {{"method", req.method}, {"path", req.path}, {"error", what}});
    set_error(res, 500, error_code::internal_error, "internal error");
  });
  // httplib's own refusals (malformed request line, URI too long, ...) get the JSON error body too.
  server_.set_error_handler(httplib::Server::HandlerWithResponse(
      [](const httplib::Request&, httplib::Response& res) {
        if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
        set_error(res, res.status, default_code(res.status), "HTTP " + std::to_string(res.status));
        // A request httplib could not parse (request line, headers, URI length) never reached
        // before_body: where it ends is unknown, and httplib would read what follows it as the next
        // request and answer that too. Tell the client to close instead of sending more after it.
        if (!current_request().active) res.set_header("Connection", "close");
        return httplib::Server::HandlerResponse::Handled;
      }));
  server_.set_logger([this](const httplib::Request& req, const httplib::Response& res) { access_log(req, res); });
}

int HttpApp::bind() {
  if (config_.port == 0) {
    const int port = server_.bind_to_any_port(config_.host);
    if (port <= 0) throw std::runtime_error("cannot listen on " + config_.host + ":0");
    return port;
  }
  if (!server_.bind_to_port(config_.host, config_.port)) {
    throw std::runtime_error("cannot listen on " + config_.host + ":" + std::to_string(config_.port) +
                             " (address in use or not available)");
  }
  return config_.port;
}

void HttpApp::serve() { server_.listen_after_bind(); }

void HttpApp::stop() { server_.stop(); }

httplib::Server::HandlerResponse HttpApp::before_body(const httplib::Request& req, httplib::Response& res) {
  using HR = httplib::Server::HandlerResponse;
  if (const auto it = req.headers.find("Accept-Encoding"); it != req.headers.end()) {
    // httplib hands the hook a const view of its own, non-const request object; changing the header it
    // picks the response's encoding from is well-defined and the only hook it offers before it encodes.
    const_cast<std::string&>(it->second) = without_brotli(it->second);
  }
  RequestContext& ctx = current_request();
  ctx.start = std::chrono::steady_clock::now();
  ctx.active = true;
  ctx.route = kUnmatchedRoute;
  ctx.project.clear();
  ctx.match.reset();

  // A refused request's body stays unread; closing the connection keeps it from being parsed as the
  // next request.
  auto refuse = [&](int status, std::string_view code, const std::string& message) {
    set_error(res, status, code, message);
    if (req.has_header("Content-Length") || req.has_header("Transfer-Encoding")) {
      res.set_header("Connection", "close");
    }
    return HR::Handled;
  };

  auto route = match_route(req.path);
  const bool ui = route && route_is_ui(route->id);
  if (is_ui_path(req.path) && !res.has_header("Content-Security-Policy")) {
    for (const auto& [name, value] : ui_security_headers()) res.set_header(name, value);
  }
  if (!route) return refuse(404, error_code::not_found, "no route for " + req.path);
  ctx.route = route->label;
  ctx.project = route->project;
  if (!route->allows(req.method)) {
    res.set_header("Allow", route->allow_header());
    return refuse(405, error_code::method_not_allowed,
                  req.method + " is not allowed on " + std::string(route->label) + " (allowed: " +
                      route->allow_header() + ")");
  }
  // The dashboard's session cookie stands in for the bearer token on reads only: SameSite=Strict keeps
  // other sites from sending it, and no write can ride on it.
  const bool read = req.method == "GET" || req.method == "HEAD";
  if (config_.token && is_api_path(req.path) &&
      !bearer_matches(req.get_header_value("Authorization"), *config_.token) && !(read && has_session(req))) {
    res.set_header("WWW-Authenticate", "Bearer realm=\"qpriod\"");
    return refuse(401, error_code::unauthorized, "missing or wrong bearer token");
  }
  if (config_.token && ui && ui_page_needs_session(route->id) && !has_session(req)) {
    const UiResponse to_login = UiRoutes::login_redirect(req.target.empty() ? req.path : req.target);
    res.status = to_login.status;
    for (const auto& [name, value] : to_login.headers) res.set_header(name, value);
    res.set_content(to_login.body, to_login.content_type);
    return HR::Handled;
  }
  if (req.has_header("Content-Length")) {
    const std::string text = req.get_header_value("Content-Length");
    char* end = nullptr;
    errno = 0;
    const unsigned long long length = std::strtoull(text.c_str(), &end, 10);
    if (text.empty() || *end != '\0' || errno == ERANGE || text.front() == '-') {
      return refuse(400, error_code::invalid_request, "malformed Content-Length");
    }
    if (length > config_.max_body_bytes) {
      return refuse(413, error_code::payload_too_large,
                    "request body of " + text + " bytes exceeds the limit of " +
                        std::to_string(config_.max_body_bytes) + " bytes");
    }
  }
  ctx.match = std::move(route);
  return HR::Unhandled;
}

void HttpApp::read_body_and_dispatch(const httplib::Request& req, httplib::Response& res,
                                     const httplib::ContentReader& reader) {
  BodyBuffer body;
  // The declared length was checked against the limit before the body was read (413 otherwise).
  if (req.has_header("Content-Length")) {
    const std::string text = req.get_header_value("Content-Length");
    std::uint64_t declared = 0;
    std::from_chars(text.data(), text.data() + text.size(), declared);
    body.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(declared, config_.max_body_bytes)));
  }
  bool too_large = false;
  const bool complete = reader([&](const char* data, std::size_t n) {
    // Chunked bodies carry no Content-Length: the limit is enforced while reading.
    if (body.size() + n > config_.max_body_bytes) {
      too_large = true;
      return false;
    }
    body.append(data, n);
    return true;
  });
  if (too_large || res.status == 413) {
    res.set_header("Connection", "close");
    set_error(res, 413, error_code::payload_too_large,
              "request body exceeds the limit of " + std::to_string(config_.max_body_bytes) + " bytes");
    return;
  }
  if (!complete) {
    res.set_header("Connection", "close");
    set_error(res, 400, error_code::invalid_request, "request body could not be read completely");
    return;
  }
  dispatch_read(req, res, body.view(), BodyBuffer::kPadding);
}

void HttpApp::dispatch_read(const httplib::Request& req, httplib::Response& res, std::string_view body,
                            std::size_t padding) {
  // The body was read here, on the worker: a slow upload holds a worker, not the lane.
  const std::optional<RouteMatch>& match = current_request().match;
  if (body.size() >= kLargeBodyBytes) return dispatch_large(match, req, res, body, padding);
  dispatch(match, req, res, body, padding);
  if (res.body.size() >= kLargeBodyBytes) bound_free_heap();
}

void HttpApp::dispatch_large(const std::optional<RouteMatch>& match, const httplib::Request& req,
                             httplib::Response& res, std::string_view body, std::size_t padding) {
  struct BoundHeapAfter {  // also when dispatch throws (httplib then answers 500)
    HttpApp& app;
    ~BoundHeapAfter() { app.bound_free_heap(); }
  } bound{*this};
  const double waited = lane_.run([&] { dispatch(match, req, res, body, padding); });
  metrics_.record_large_request(waited);
}

void HttpApp::bound_free_heap() {
  if (release_free_heap_beyond(config_.heap_retain_mib << 20)) metrics_.record_heap_release();
}

void HttpApp::dispatch(const std::optional<RouteMatch>& match, const httplib::Request& req, httplib::Response& res,
                       std::string_view body, std::size_t padding) {
  if (!match) {
    // before_body answers every refused request; reaching here means a handler was registered too broadly.
    set_error(res, 404, error_code::not_found, "no route for " + req.path);
    return;
  }
  if (route_is_ui(match->id)) {
    UiResponse page = ui_.handle(*match, req.method, req.get_param_value("next"), body);
    res.status = page.status;
    for (const auto& [name, value] : page.headers) res.set_header(name, value);
    res.set_content(std::move(page.body), page.content_type);
    return;
  }
  ApiResponse answer = routes_.handle(*match, req.method, req.params, body, padding);
  res.status = answer.status;
  res.set_content(std::move(answer.body), answer.content_type);
}

bool HttpApp::has_session(const httplib::Request& req) const {
  const std::string header = req.get_header_value("Cookie");  // by value: the view below points into it
  const auto value = cookie_value(header, SessionKeys::kCookieName);
  return value && sessions_.valid(*value, SessionKeys::now_unix_seconds());
}

void HttpApp::access_log(const httplib::Request& req, const httplib::Response& res) {
  RequestContext& ctx = current_request();
  double seconds = 0.0;
  std::string_view route = kUnmatchedRoute;
  if (ctx.active) {
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - ctx.start).count();
    route = ctx.route;
  }
  metrics_.record_request(route, req.method, res.status, seconds);
  log_event(res.status >= 500 ? spdlog::level::warn : spdlog::level::info, "request",
            {{"method", req.method},
             {"route", route},
             {"status", res.status},
             {"ms", std::round(seconds * 1e6) / 1e3},
             {"project", ctx.project}});
  ctx.active = false;
  ctx.project.clear();
}

}  // namespace qprio::server
