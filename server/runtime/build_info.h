// Build identity of qpriod (version string) for --version, logs and /metrics.
// Constants only; thread-safe.
#pragma once

#include <string_view>

namespace qprio::server {
std::string_view version() noexcept;
}
