#include "server/http/request_context.h"

namespace qprio::server {

RequestContext& current_request() noexcept {
  thread_local RequestContext context;
  return context;
}

}  // namespace qprio::server
