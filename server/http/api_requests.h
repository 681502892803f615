// The API's requests as HTTP carries them, read into the service's request types
// (server/service/requests.h): the JSON bodies (one forward read each, server/http/json_reader.h) and the
// query strings. Every check happens here, before anything is written, and a refusal is an ApiError
// 400 naming the offending field (invalid_json, with the byte, for a body that is not JSON).
// Pure functions; thread-safe.
#pragma once

#include <httplib.h>

#include <cstddef>
#include <string_view>

#include "server/service/requests.h"

namespace qprio::server {

// `padding`: zero bytes readable after the body's end (BodyBuffer::kPadding lets the reader read it in
// place; with fewer it reads a copy).
// POST .../cycles.
CycleRequest parse_cycle_body(std::string_view body, std::size_t padding = 0);
// POST .../prioritize.
PrioritizeRequest parse_prioritize_body(std::string_view body, std::size_t padding = 0);
// PUT .../settings: {"full_every": N}. Unknown members are refused, naming them.
SettingsRequest parse_settings_body(std::string_view body);

// The shape of a GET prioritize answer (the CLI's runner formats are client::OrderFormat).
enum class PrioritizeResponseFormat { json, text };
// GET .../prioritize: the service's query and the answer's shape.
struct PrioritizeGet {
  PrioritizeQuery query;
  PrioritizeResponseFormat format = PrioritizeResponseFormat::json;
};
PrioritizeGet parse_prioritize_query(const httplib::Params& params);

// GET .../evaluation?limit=N.
inline constexpr std::size_t kDefaultEvaluationLimit = 100;
inline constexpr std::size_t kMaxEvaluationLimit = 10000;
std::size_t parse_evaluation_limit(const httplib::Params& params);

// GET .../subsets?shares=0.1,0.2&cycles=N.
SubsetsQuery parse_subsets_query(const httplib::Params& params);

}  // namespace qprio::server
