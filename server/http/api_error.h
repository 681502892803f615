// ApiError: a request the daemon refuses, carrying the HTTP status and the stable error code of the
// JSON error body {"error":{"code","message"}}; the service's refusals (ServiceError) map to one.
// Plain value type; thread-safe to throw and copy.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

#include "server/service/service_error.h"

namespace qprio::server {

class ApiError : public std::runtime_error {
 public:
  ApiError(int status, std::string code, const std::string& message)
      : std::runtime_error(message), status_(status), code_(std::move(code)) {}
  int status() const noexcept { return status_; }
  const std::string& code() const noexcept { return code_; }

 private:
  int status_;
  std::string code_;
};

// Stable codes clients may switch on; documented in docs/API.md.
namespace error_code {
inline constexpr std::string_view invalid_json = "invalid_json";
inline constexpr std::string_view invalid_request = "invalid_request";
inline constexpr std::string_view invalid_project = "invalid_project";
inline constexpr std::string_view unauthorized = "unauthorized";
inline constexpr std::string_view not_found = "not_found";
inline constexpr std::string_view project_not_found = "project_not_found";
inline constexpr std::string_view cycle_not_found = "cycle_not_found";
inline constexpr std::string_view test_not_found = "test_not_found";
inline constexpr std::string_view method_not_allowed = "method_not_allowed";
inline constexpr std::string_view cycle_conflict = "cycle_conflict";
inline constexpr std::string_view payload_too_large = "payload_too_large";
inline constexpr std::string_view internal_error = "internal_error";
inline constexpr std::string_view not_ready = "not_ready";
}  // namespace error_code

inline ApiError bad_request(const std::string& message) {
  return ApiError(400, std::string(error_code::invalid_request), message);
}

// The status and code a service refusal means to a client, with its message.
ApiError api_error_of(const ServiceError& error);

// {"error":{"code":...,"message":...}} serialised; invalid UTF-8 in the message is replaced, never thrown.
std::string error_body(std::string_view code, std::string_view message);

}  // namespace qprio::server
