// Bearer-token check for /api/v1 requests, comparing in time independent of where the tokens differ.
// Pure functions; thread-safe.
#pragma once

#include <string_view>

namespace qprio::server {

// Compares every byte of the longer input, so timing reveals at most the lengths.
bool constant_time_equal(std::string_view a, std::string_view b) noexcept;

// True when `authorization` is "Bearer <token>" for exactly `token` (scheme case-insensitive).
bool bearer_matches(std::string_view authorization, std::string_view token) noexcept;

}  // namespace qprio::server
