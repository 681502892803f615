// Fuzzes the Taxi-v3 hyperparameters as qpriod receives them: a POST body (JSON depth check and parse,
// then parse_taxi_params) or, when the input starts with '?', a query string split into key/value
// pairs. Contract: never an exception other than the body's 4xx ApiError; an accepted set passes
// validate() and survives its JSON form unchanged; a refusal names a field or the whole input.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/taxi/taxi_benchmark.h"
#include "server/http/api_error.h"
#include "server/http/json_input.h"
#include "tests/fuzz/fuzz_check.h"

using namespace qprio;

namespace {

void check(const taxi::TaxiParamsResult& parsed) {
  if (!parsed.ok()) {
    FUZZ_CHECK(!parsed.error->message().empty());
    return;
  }
  FUZZ_CHECK(!taxi::validate(parsed.params).has_value());
  const nlohmann::json as_json = taxi::to_json(parsed.params);
  const taxi::TaxiParamsResult again = taxi::parse_taxi_params(as_json);
  FUZZ_CHECK(again.ok());
  FUZZ_CHECK(taxi::to_json(again.params) == as_json);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view input(reinterpret_cast<const char*>(data), size);
  if (!input.empty() && input.front() == '?') {
    input.remove_prefix(1);
    std::vector<std::pair<std::string, std::string>> pairs;
    while (!input.empty()) {
      const std::size_t amp = input.find('&');
      const std::string_view pair = input.substr(0, amp);
      const std::size_t eq = pair.find('=');
      pairs.emplace_back(std::string(pair.substr(0, eq)),
                         eq == std::string_view::npos ? std::string() : std::string(pair.substr(eq + 1)));
      if (amp == std::string_view::npos) break;
      input.remove_prefix(amp + 1);
    }
    check(taxi::parse_taxi_params(pairs));
    return 0;
  }
  nlohmann::json body;
  try {
    body = server::parse_json_body(input);
  } catch (const server::ApiError& e) {
    FUZZ_CHECK(e.status() >= 400 && e.status() < 500);
    return 0;
  }
  check(taxi::parse_taxi_params(body));
  return 0;
}
