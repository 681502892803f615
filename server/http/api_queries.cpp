// The query strings of GET prioritize, evaluation and subsets (server/http/api_requests.h).
#include "core/tcp/shards.h"
#include "server/http/api_error.h"
#include "server/http/api_requests.h"
#include "server/http/query_params.h"
#include "server/http/subset_request.h"
#include "server/service/validation.h"

namespace qprio::server {

PrioritizeGet parse_prioritize_query(const httplib::Params& params) {
  PrioritizeGet get;
  PrioritizeQuery& query = get.query;
  if (auto cycle = query_param(params, "cycle")) {
    if (!valid_cycle_id(*cycle)) {
      throw bad_request("cycle must be 1 to " + std::to_string(kMaxCycleIdBytes) +
                        " bytes of valid UTF-8 without control characters");
    }
    query.cycle = std::move(*cycle);
  }
  if (auto budget = query_param(params, "time_budget")) {
    query.time_budget = parse_seconds_text(*budget, "time_budget", kMaxTimeBudgetSeconds);
  }
  if (auto limit = query_param(params, "limit")) query.limit = parse_count_param(*limit, "limit", 1, kMaxPrioritizeTests);
  if (auto shards = query_param(params, "shards")) query.shards = parse_count_param(*shards, "shards", 1, tcp::kMaxShards);
  if (auto format = query_param(params, "format")) {
    if (*format == "json") {
      get.format = PrioritizeResponseFormat::json;
    } else if (*format == "text") {
      get.format = PrioritizeResponseFormat::text;
    } else {
      throw bad_request("format must be json or text, got '" + *format + "'");
    }
  }
  parse_subset_query(params, query.subset);
  check_single_subset(query.time_budget, query.subset);
  return get;
}

std::size_t parse_evaluation_limit(const httplib::Params& params) {
  return parse_count_param(params, "limit", kDefaultEvaluationLimit, 1, kMaxEvaluationLimit);
}

SubsetsQuery parse_subsets_query(const httplib::Params& params) {
  SubsetsQuery query;
  if (auto text = query_param(params, "shares")) {
    query.shares.clear();
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = text->find(',', start);
      const std::string item = text->substr(start, comma == std::string::npos ? std::string::npos : comma - start);
      if (query.shares.size() == kMaxReportShares) {
        throw bad_request("shares may hold at most " + std::to_string(kMaxReportShares) + " values");
      }
      query.shares.push_back(parse_share_text(item, "shares[" + std::to_string(query.shares.size()) + "]"));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
  }
  if (auto text = query_param(params, "cycles")) {
    query.cycles = static_cast<std::size_t>(parse_integer_text(*text, "cycles", 1, kMaxConfidenceCycles));
  }
  return query;
}

}  // namespace qprio::server
