// A JSON body as a nlohmann tree, for the one body whose reader takes a tree: the taxi benchmark's
// parameters (taxi::parse_taxi_params, core/taxi). The nesting-depth limit is checked before the parser
// runs, and parse errors are reported with the parser's byte position. The API's other bodies are read
// without a tree (server/http/json_reader.h). Pure functions; thread-safe.
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <optional>
#include <string_view>

#include "server/http/json_depth.h"

namespace qprio::server {

// Byte offset (0-based) of the bracket that first exceeds max_depth, or nullopt. Brackets inside
// strings do not count. nlohmann's parser itself is iterative, but a 32 MiB body of '[' would still
// build tens of millions of nested values and recursive copies/dumps could overflow the stack.
std::optional<std::size_t> find_excess_depth(std::string_view text, std::size_t max_depth) noexcept;

// Depth check, then parse. Throws ApiError 400 "invalid_json" naming the byte position.
nlohmann::json parse_json_body(std::string_view body);

}  // namespace qprio::server
