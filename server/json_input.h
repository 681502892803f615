// Parsing request bodies into JSON safely: a nesting-depth limit checked before the parser runs,
// and parse errors reported with the parser's byte position. Pure functions; thread-safe.
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <optional>
#include <string_view>

namespace qprio::server {

// Deep enough for every qpriod body (at most 4 levels) with room for clients' extra fields.
inline constexpr std::size_t kMaxJsonDepth = 32;

// Byte offset (0-based) of the bracket that first exceeds max_depth, or nullopt. Brackets inside
// strings do not count. nlohmann's parser itself is iterative, but a 32 MiB body of '[' would still
// build tens of millions of nested values and recursive copies/dumps could overflow the stack.
std::optional<std::size_t> find_excess_depth(std::string_view text, std::size_t max_depth) noexcept;

// Depth check, then parse. Throws ApiError 400 "invalid_json" naming the byte position.
nlohmann::json parse_json_body(std::string_view body);

}  // namespace qprio::server
