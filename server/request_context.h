// RequestContext: what the access log needs about the request a worker thread is serving (start time,
// route label, project). thread_local because httplib runs one request at a time per worker thread and
// its logger callback gets no user data; reset by the pre-routing hook of every request.
#pragma once

#include <chrono>
#include <string>
#include <string_view>

namespace qprio::server {

struct RequestContext {
  std::chrono::steady_clock::time_point start{};
  std::string_view route;  // points at a static route label
  std::string project;
  bool active = false;
};

RequestContext& current_request() noexcept;

}  // namespace qprio::server
