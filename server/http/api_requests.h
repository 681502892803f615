// The request bodies and query strings of the /api/v1 endpoints as validated typed values. Every check
// happens here, before anything is written, and a refusal names the offending field.
// Pure functions; thread-safe.
#pragma once

#include <httplib.h>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/tcp/result.h"
#include "core/util/name_list.h"
#include "server/http/subset_request.h"

namespace qprio::server {

struct CycleRequest {
  std::string cycle;
  std::vector<tcp::TestResult> results;
  std::optional<std::string> revision;  // the commit the cycle tested (1..256 bytes), part of the content
  // The files the cycle's change touched (canonical_changed_files: sorted, distinct), part of the content;
  // empty when the POST gave none (then those of the served order for the cycle id count).
  std::vector<std::string> changed_files;
  // The order the tests actually ran (distinct ids, each the test of a result), part of the content when
  // given. Empty: not given (an empty array says nothing either), the served or model order is scored.
  std::vector<std::string> executed_order;
  std::string content_hash;  // tells a retry (same content) from a conflict (different content)
};

struct PrioritizeRequest {
  util::NameList tests;  // distinct, in the order given (later duplicates dropped)
  std::optional<std::string> cycle;
  std::optional<double> time_budget;
  std::optional<std::size_t> shards;  // 1..tcp::kMaxShards: also deal the order out to this many jobs
  // The files the change under test touched (sorted, distinct); kept with the served order when `cycle`
  // is given. Empty: none given.
  std::vector<std::string> changed_files;
  SubsetFields subset;  // time_share, confidence, full runs (at most one of time_budget, time_share, confidence)
};

// The shape of a GET prioritize answer (the CLI's runner formats are client::OrderFormat).
enum class PrioritizeResponseFormat { json, text };

struct PrioritizeQuery {
  std::optional<std::string> cycle;
  std::optional<double> time_budget;
  std::optional<std::size_t> limit;
  std::optional<std::size_t> shards;
  PrioritizeResponseFormat format = PrioritizeResponseFormat::json;
  SubsetFields subset;
};

inline constexpr std::size_t kDefaultEvaluationLimit = 100;
inline constexpr std::size_t kMaxEvaluationLimit = 10000;
inline constexpr std::size_t kMaxPrioritizeTests = 1'000'000;

// Throw ApiError 400 (invalid_json / invalid_request) naming the field.
CycleRequest parse_cycle_request(const nlohmann::json& body);
PrioritizeRequest parse_prioritize_request(const nlohmann::json& body);
// The same from the body's text: parse_json_body, then the function above, for the same request or the
// same refusal; a well-formed body is read straight into the request without a json tree.
CycleRequest parse_cycle_body(std::string_view body);
PrioritizeRequest parse_prioritize_body(std::string_view body);
// That fast path alone: the request, or empty when it leaves the body to the tree path. Never throws
// ApiError (a body it would refuse is left to the tree path, which names the reason).
std::optional<CycleRequest> scan_cycle_body(std::string_view body);
std::optional<PrioritizeRequest> scan_prioritize_body(std::string_view body);
PrioritizeQuery parse_prioritize_query(const httplib::Params& params);
std::size_t parse_evaluation_limit(const httplib::Params& params);
// The integer query parameter `key` in min..max, `fallback` when absent; 400 naming it otherwise.
std::size_t parse_count_param(const httplib::Params& params, const char* key, std::size_t fallback, std::size_t min,
                              std::size_t max);

// The one value of query parameter `key`, empty when absent; throws ApiError 400 when it is given twice.
std::optional<std::string> query_param(const httplib::Params& params, const char* key);
// A plain decimal integer in min..max; throws ApiError 400 naming `field` and quoting the text.
std::size_t parse_count_param(const std::string& text, const char* field, std::size_t min, std::size_t max);

// Hex digest over a canonical encoding of the cycle id and its results (order, names, verdicts,
// durations, features, flaky marks, files). Not cryptographic: it guards against accidental reuse of a
// cycle id. The revision, a result's file, the changed files and the executed order are fed only when
// given, so cycles without them hash as before they existed.
std::string content_hash(const std::string& cycle, const std::vector<tcp::TestResult>& results,
                         const std::optional<std::string>& revision = std::nullopt,
                         std::span<const std::string> changed_files = {},
                         std::span<const std::string> executed_order = {});
// A list of changed files as requests hold it: sorted by bytes, duplicates merged.
void canonical_changed_files(std::vector<std::string>& files);
inline constexpr std::size_t kMaxRevisionBytes = 256;

}  // namespace qprio::server
