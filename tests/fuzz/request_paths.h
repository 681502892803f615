// The fuzz targets' oracle for the two ways a request body is read (server/http/api_requests.h): the fast
// scan straight into the typed request, and the json tree path that holds every refusal's message. For
// any bytes, parse_*_body (what the daemon runs) must give the tree path's request or its refusal (same
// status, code and message), and the scan alone may answer only what the tree path accepts, with the
// same request. Header-only; each target is single-threaded.
#pragma once

#include <cstring>
#include <optional>
#include <string>
#include <string_view>

#include "server/http/api_error.h"
#include "server/http/api_requests.h"
#include "server/http/json_input.h"
#include "tests/fuzz/fuzz_check.h"

namespace qprio::fuzz {

struct Refusal {
  int status = 0;
  std::string code;
  std::string message;
  bool operator==(const Refusal&) const = default;
};

// Durations and budgets compared bit for bit: -0 and 0 are different readings of the body.
inline bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

inline bool same_request(const server::CycleRequest& a, const server::CycleRequest& b) {
  if (a.cycle != b.cycle || a.revision != b.revision || a.content_hash != b.content_hash ||
      a.changed_files != b.changed_files || a.executed_order != b.executed_order || a.results.size() != b.results.size())
    return false;
  for (std::size_t i = 0; i < a.results.size(); ++i) {
    const tcp::TestResult& x = a.results[i];
    const tcp::TestResult& y = b.results[i];
    if (x.test != y.test || x.verdict != y.verdict || !same_bits(x.duration, y.duration) || x.flaky != y.flaky ||
        x.file != y.file || x.features.size() != y.features.size())
      return false;
    for (std::size_t f = 0; f < x.features.size(); ++f)
      if (x.features[f].first != y.features[f].first || !same_bits(x.features[f].second, y.features[f].second))
        return false;
  }
  return true;
}

inline bool same_request(const server::PrioritizeRequest& a, const server::PrioritizeRequest& b) {
  if (a.tests != b.tests || a.cycle != b.cycle || a.shards != b.shards || a.changed_files != b.changed_files ||
      a.time_budget.has_value() != b.time_budget.has_value())
    return false;
  // The subset members (time_share, confidence, full runs) read the same by every path, shares bit for bit.
  const auto same_share = [](const std::optional<double>& x, const std::optional<double>& y) {
    return x.has_value() == y.has_value() && (!x || same_bits(*x, *y));
  };
  if (!same_share(a.subset.time_share, b.subset.time_share) || !same_share(a.subset.confidence, b.subset.confidence) ||
      a.subset.confidence_cycles != b.subset.confidence_cycles || a.subset.full_every != b.subset.full_every ||
      a.subset.full != b.subset.full || a.subset.full_reason != b.subset.full_reason)
    return false;
  return !a.time_budget || same_bits(*a.time_budget, *b.time_budget);
}

// Reads `body` the three ways and checks they agree; returns the tree path's request, or empty after a
// refusal (which must be a 4xx: anything else escaping would be a 500).
template <class Request, class Tree, class Whole, class Scan>
std::optional<Request> read_all_ways(std::string_view body, Tree tree, Whole whole, Scan scan) {
  std::optional<Request> want;
  std::optional<Refusal> refused;
  try {
    want = tree(body);
  } catch (const server::ApiError& e) {
    FUZZ_CHECK(e.status() >= 400 && e.status() < 500);
    refused = Refusal{e.status(), e.code(), e.what()};
  }
  try {
    const Request got = whole(body);
    FUZZ_CHECK(want.has_value());
    FUZZ_CHECK(same_request(got, *want));
  } catch (const server::ApiError& e) {
    FUZZ_CHECK(refused.has_value());
    FUZZ_CHECK((Refusal{e.status(), e.code(), e.what()} == *refused));
  }
  if (const std::optional<Request> fast = scan(body)) {
    FUZZ_CHECK(want.has_value());
    FUZZ_CHECK(same_request(*fast, *want));
  }
  return want;
}

}  // namespace qprio::fuzz
