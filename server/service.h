// Service: what the HTTP layer asks of the daemon behind it (the /api/v1 handlers, readiness, sizes),
// so the HTTP plumbing stays independent of storage and models. Implementations must be thread-safe:
// every method is called concurrently from the worker threads.
#pragma once

#include <httplib.h>

#include <cstdint>
#include <string_view>

#include "server/router.h"

namespace qprio::server {

class Service {
 public:
  virtual ~Service() = default;
  // Handles a matched /api/v1 route whose method is allowed; `body` is the complete request body.
  // Throws ApiError for refusals; any other exception becomes a 500.
  virtual void handle(const RouteMatch& route, const httplib::Request& request, httplib::Response& response,
                      std::string_view body) = 0;
  virtual bool ready() = 0;                     // the database answers
  virtual std::uint64_t database_bytes() = 0;   // database file + WAL
  virtual std::size_t cached_projects() = 0;
};

}  // namespace qprio::server
