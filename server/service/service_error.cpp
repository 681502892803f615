#include "server/service/service_error.h"

namespace qprio::server {

ServiceError project_not_found(const std::string& project) {
  return ServiceError(ServiceErrorKind::project_not_found, "project", "no project named '" + project + "'");
}

ServiceError invalid_field(std::string field, const std::string& message) {
  return ServiceError(ServiceErrorKind::invalid_request, std::move(field), message);
}

}  // namespace qprio::server
