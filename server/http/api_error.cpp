#include "server/http/api_error.h"

#include <nlohmann/json.hpp>

namespace qprio::server {

ApiError api_error_of(const ServiceError& error) {
  const auto answer = [&](int status, std::string_view code) { return ApiError(status, std::string(code), error.what()); };
  switch (error.kind()) {
    case ServiceErrorKind::invalid_request: return answer(400, error_code::invalid_request);
    case ServiceErrorKind::invalid_project: return answer(400, error_code::invalid_project);
    case ServiceErrorKind::project_not_found: return answer(404, error_code::project_not_found);
    case ServiceErrorKind::cycle_not_found: return answer(404, error_code::cycle_not_found);
    case ServiceErrorKind::test_not_found: return answer(404, error_code::test_not_found);
    case ServiceErrorKind::cycle_conflict: return answer(409, error_code::cycle_conflict);
  }
  return answer(500, error_code::internal_error);
}

std::string error_body(std::string_view code, std::string_view message) {
  nlohmann::json body = {{"error", {{"code", std::string(code)}, {"message", std::string(message)}}}};
  return body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace qprio::server
