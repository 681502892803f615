// Fuzzes the prioritize inputs: the POST .../prioritize body (parse_prioritize_body, checked against a
// reference JSON parser: tests/fuzz/request_reference.h) and,
// when the input starts with '?', the GET query string (split on '&' and '=' the way the HTTP layer
// hands it over) for parse_prioritize_query and parse_evaluation_limit. Contract: refusals are 4xx
// ApiErrors; accepted values are in their documented ranges.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <string_view>

#include "core/tcp/shards.h"
#include "server/http/api_error.h"
#include "server/http/api_requests.h"
#include "server/service/validation.h"
#include "tests/fuzz/fuzz_check.h"
#include "tests/fuzz/request_reference.h"

using namespace qprio;

namespace {

void check_budget(const std::optional<double>& budget) {
  if (budget) FUZZ_CHECK(std::isfinite(*budget) && *budget >= 0.0 && *budget <= server::kMaxTimeBudgetSeconds);
}

httplib::Params split_query(std::string_view query) {
  httplib::Params params;
  while (!query.empty()) {
    const std::size_t amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    const std::size_t eq = pair.find('=');
    params.emplace(std::string(pair.substr(0, eq)), eq == std::string_view::npos ? std::string() : std::string(pair.substr(eq + 1)));
    if (amp == std::string_view::npos) break;
    query.remove_prefix(amp + 1);
  }
  return params;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  if (!input.empty() && input.front() == '?') {
    const httplib::Params params = split_query(input.substr(1));
    try {
      const server::PrioritizeQuery query = server::parse_prioritize_query(params).query;
      check_budget(query.time_budget);
      if (query.limit) FUZZ_CHECK(*query.limit >= 1);
    } catch (const server::ApiError& e) {
      FUZZ_CHECK(e.status() >= 400 && e.status() < 500);
    }
    try {
      const std::size_t limit = server::parse_evaluation_limit(params);
      FUZZ_CHECK(limit >= 1 && limit <= server::kMaxEvaluationLimit);
    } catch (const server::ApiError& e) {
      FUZZ_CHECK(e.status() >= 400 && e.status() < 500);
    }
    return 0;
  }
  const std::optional<server::PrioritizeRequest> read = fuzz::read_checked<server::PrioritizeRequest>(
      input, [](std::string_view b, std::size_t padding) { return server::parse_prioritize_body(b, padding); });
  if (!read) return 0;
  const server::PrioritizeRequest& request = *read;
  check_budget(request.time_budget);
  FUZZ_CHECK(request.tests.size() <= server::kMaxPrioritizeTests);
  const std::set<std::string_view> distinct(request.tests.begin(), request.tests.end());
  FUZZ_CHECK(distinct.size() == request.tests.size());
  for (const std::string_view t : request.tests) FUZZ_CHECK(server::valid_test_name(t));
  if (request.cycle) FUZZ_CHECK(server::valid_cycle_id(*request.cycle));
  if (request.shards) FUZZ_CHECK(*request.shards >= 1 && *request.shards <= tcp::kMaxShards);
  return 0;
}
