// Fuzzes a POST .../cycles body: parse_cycle_body (simdjson's reading, the depth limit, the cycle's
// validation) checked against a reference JSON parser (tests/fuzz/request_reference.h). Contract: a
// refusal is an ApiError with a 4xx status (anything else escaping would be a 500), and an accepted cycle
// has finite, bounded durations whose aggregates (sums, APFD, APFDc, NRPA) are finite and a content hash.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "core/tcp/metrics.h"
#include "core/tcp/result.h"
#include "server/http/api_requests.h"
#include "server/service/cycle_identity.h"
#include "server/service/validation.h"
#include "tests/fuzz/fuzz_check.h"
#include "tests/fuzz/request_reference.h"

using namespace qprio;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view body(reinterpret_cast<const char*>(data), size);
  std::optional<server::CycleRequest> read =
      fuzz::read_checked<server::CycleRequest>(body, [](std::string_view b, std::size_t padding) {
        return server::parse_cycle_body(b, padding);
      });
  if (!read) return 0;
  server::CycleRequest& request = *read;
  FUZZ_CHECK(server::valid_cycle_id(request.cycle));
  server::canonical_changed_files(request.changed_files);
  FUZZ_CHECK(server::cycle_content_hash(request).size() == 32);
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
