// Fuzzes a POST .../cycles body: the JSON depth check and parse, then the cycle validation, on both the
// fast scan and the json tree path (tests/fuzz/request_paths.h: they must agree). Contract: a refusal is
// an ApiError with a 4xx status (anything else escaping would be a 500), and an accepted cycle has
// finite, bounded durations whose aggregates (sums, APFD, APFDc, NRPA) are finite.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "core/tcp/metrics.h"
#include "core/tcp/result.h"
#include "server/http/api_error.h"
#include "server/http/api_requests.h"
#include "server/http/json_input.h"
#include "server/service/validation.h"
#include "tests/fuzz/fuzz_check.h"
#include "tests/fuzz/request_paths.h"

using namespace qprio;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view body(reinterpret_cast<const char*>(data), size);
  const std::optional<server::CycleRequest> read = fuzz::read_all_ways<server::CycleRequest>(
      body, [](std::string_view b) { return server::parse_cycle_request(server::parse_json_body(b)); },
      [](std::string_view b) { return server::parse_cycle_body(b); },
      [](std::string_view b) { return server::scan_cycle_body(b); });
  if (!read) return 0;
  const server::CycleRequest& request = *read;
  FUZZ_CHECK(!request.cycle.empty());
  FUZZ_CHECK(!request.content_hash.empty());
  double total = 0.0;
  for (const tcp::TestResult& r : request.results) {
    FUZZ_CHECK(std::isfinite(r.duration) && r.duration >= 0.0 && r.duration <= server::kMaxDurationSeconds);
    for (const auto& [name, value] : r.features) FUZZ_CHECK(std::isfinite(value));
    total += r.duration;
  }
  FUZZ_CHECK(std::isfinite(total));
  const std::vector<tcp::MergedResult> merged = tcp::merge_retries(request.results);
  std::vector<tcp::RankedOutcome> ranked;
  for (const tcp::MergedResult& m : merged) {
    FUZZ_CHECK(std::isfinite(m.duration));
    if (!m.skipped()) ranked.push_back({m.failed(), m.duration});
  }
  for (int pass = 0; pass < 2; ++pass) {
    const tcp::CycleScores s = tcp::score(ranked);
    if (s.apfd) FUZZ_CHECK(std::isfinite(*s.apfd));
    if (s.apfdc) FUZZ_CHECK(std::isfinite(*s.apfdc));
    if (s.nrpa) FUZZ_CHECK(std::isfinite(*s.nrpa));
    std::vector<tcp::RankedOutcome> reversed(ranked.rbegin(), ranked.rend());
    ranked.swap(reversed);
  }
  return 0;
}
