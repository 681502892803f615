// ServiceError: a request ProjectService refuses, as a typed value: what kind of refusal it is, the
// request field it is about (empty when none) and a message for the client that names it. The HTTP layer
// maps the kind to a status and an error code (server/http/api_error.h). Plain value type; thread-safe
// to throw and copy.
#pragma once

#include <stdexcept>
#include <string>

namespace qprio::server {

enum class ServiceErrorKind {
  invalid_request,    // a field breaks its rule
  invalid_project,    // the project name breaks its rule
  project_not_found,
  cycle_not_found,
  test_not_found,
  cycle_conflict,     // the cycle id was recorded with different content
};

class ServiceError : public std::runtime_error {
 public:
  ServiceError(ServiceErrorKind kind, std::string field, const std::string& message)
      : std::runtime_error(message), kind_(kind), field_(std::move(field)) {}
  ServiceErrorKind kind() const noexcept { return kind_; }
  const std::string& field() const noexcept { return field_; }

 private:
  ServiceErrorKind kind_;
  std::string field_;
};

// The refusals the service's files share.
ServiceError project_not_found(const std::string& project);
ServiceError invalid_field(std::string field, const std::string& message);

}  // namespace qprio::server
