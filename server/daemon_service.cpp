#include "server/daemon_service.h"

#include "server/api_error.h"

namespace qprio::server {

namespace {

// Serves until the storage layer is linked in: health and metrics work, the API answers 503.
class HealthOnlyService final : public Service {
 public:
  void handle(const RouteMatch&, const httplib::Request&, httplib::Response&, std::string_view) override {
    throw ApiError(503, std::string(error_code::not_ready), "the project API is not available in this build");
  }
  bool ready() override { return false; }
  std::uint64_t database_bytes() override { return 0; }
  std::size_t cached_projects() override { return 0; }
};

}  // namespace

std::unique_ptr<Service> open_daemon_service(const Config&, Metrics&) { return std::make_unique<HealthOnlyService>(); }

}  // namespace qprio::server
