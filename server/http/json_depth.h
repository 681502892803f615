// The nesting-depth limit of request bodies, shared by both readers of JSON text (json_reader for the
// API's bodies, json_input for the taxi benchmark's parameters). A constant; thread-safe.
#pragma once

#include <cstddef>

namespace qprio::server {

// Deep enough for every qpriod body (at most 4 levels) with room for clients' extra fields.
inline constexpr std::size_t kMaxJsonDepth = 32;

}  // namespace qprio::server
