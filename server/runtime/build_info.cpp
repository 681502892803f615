#include "server/runtime/build_info.h"

namespace qprio::server {
std::string_view version() noexcept { return QPRIO_VERSION; }
}  // namespace qprio::server
