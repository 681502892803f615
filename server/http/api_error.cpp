#include "server/http/api_error.h"

#include <nlohmann/json.hpp>

namespace qprio::server {

std::string error_body(std::string_view code, std::string_view message) {
  nlohmann::json body = {{"error", {{"code", std::string(code)}, {"message", std::string(message)}}}};
  return body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

}  // namespace qprio::server
