// The daemon's Service: the /api/v1 endpoints over the store, the per-project model cache and the
// taxi benchmark. Thread-safe (see Service).
#pragma once

#include <memory>

#include "server/config.h"
#include "server/metrics.h"
#include "server/service.h"

namespace qprio::server {

// Opens the database (applying migrations) and builds the service. Throws when the database cannot
// be opened or is newer than this binary.
std::unique_ptr<Service> open_daemon_service(const Config& config, Metrics& metrics);

}  // namespace qprio::server
