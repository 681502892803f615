// The fuzz targets' oracle for the request bodies (server/http/api_requests.h): a reference JSON
// parser (nlohmann behind the same depth limit: parse_json_body). For any bytes, parse_*_body must refuse
// what the reference refuses as invalid_json; for JSON the reference accepts it must never answer
// invalid_json, and must read the body exactly as it reads the reference's own writing of it (its dump:
// one spelling per value, members by name, a repeated member's last value): the same request, or the
// same refusal (status, code, and message up to a value it quotes as written). Every refusal is a 4xx.
// Two kinds of body are only held to the 4xx contract: one with a NUL byte, which ends the reference's
// input (text after it is never read) while JSON has no place for one, and one with a number whose
// exponent has more than 19 digits, leading zeros included (0e10000000000000000000, 3e00000000000000000000),
// which simdjson refuses and the reference reads (as 0 and 3). The body is read both from a copy and in place
// (from a BodyBuffer, with its padding): the two readings must be the same.
// Header-only; each target is single-threaded.
#pragma once

#include <cstring>
#include <optional>
#include <string>
#include <string_view>

#include "server/http/api_error.h"
#include "server/http/api_requests.h"
#include "server/http/body_buffer.h"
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
  if (a.cycle != b.cycle || a.revision != b.revision || a.changed_files != b.changed_files ||
      a.executed_order != b.executed_order || a.results.size() != b.results.size())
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

inline bool has_nul_or_huge_exponent(std::string_view body) {
  if (body.find('\0') != std::string_view::npos) return true;
  for (std::size_t i = 1; i < body.size(); ++i) {
    if ((body[i] != 'e' && body[i] != 'E') || !((body[i - 1] >= '0' && body[i - 1] <= '9') || body[i - 1] == '.')) continue;
    std::size_t k = i + 1;
    if (k < body.size() && (body[k] == '+' || body[k] == '-')) ++k;
    std::size_t digits = 0;  // leading zeros count: simdjson refuses 3e00000000000000000000 too
    while (k < body.size() && body[k] >= '0' && body[k] <= '9') ++k, ++digits;
    if (digits > 19) return true;
  }
  return false;
}

// A refusal's message up to the value it quotes ("..., got 0.5"): the reference writes values its own way.
inline std::string unquoted(const std::string& message) { return message.substr(0, message.find(", got ")); }

template <class Request, class Parse>
std::optional<Request> outcome(std::string_view body, std::size_t padding, Parse parse, std::optional<Refusal>& refused) {
  try {
    return parse(body, padding);
  } catch (const server::ApiError& e) {
    FUZZ_CHECK(e.status() >= 400 && e.status() < 500);
    refused = Refusal{e.status(), e.code(), unquoted(e.what())};
  }
  return std::nullopt;
}

// Reads `body` and checks it against the reference; returns the request, or empty after a refusal.
template <class Request, class Parse>
std::optional<Request> read_checked(std::string_view body, Parse parse) {
  std::optional<Refusal> refused;
  std::optional<Request> got = outcome<Request>(body, 0, parse, refused);
  server::BodyBuffer buffer;
  buffer.append(body.data(), body.size());
  std::optional<Refusal> refused_in_place;
  const std::optional<Request> in_place =
      outcome<Request>(buffer.view(), server::BodyBuffer::kPadding, parse, refused_in_place);
  FUZZ_CHECK(got.has_value() == in_place.has_value());
  if (got) FUZZ_CHECK(same_request(*got, *in_place));
  if (refused) FUZZ_CHECK(*refused == *refused_in_place);
  if (has_nul_or_huge_exponent(body)) return got;
  std::optional<nlohmann::json> tree;
  try {
    tree = server::parse_json_body(body);
  } catch (const server::ApiError&) {
  }
  if (!tree) {
    FUZZ_CHECK(refused.has_value() && refused->code == "invalid_json");
    return got;
  }
  FUZZ_CHECK(!refused || refused->code != "invalid_json");
  const std::string spelled = tree->dump();
  std::optional<Refusal> refused_spelled;
  const std::optional<Request> want = outcome<Request>(spelled, 0, parse, refused_spelled);
  FUZZ_CHECK(got.has_value() == want.has_value());
  if (got) FUZZ_CHECK(same_request(*got, *want));
  if (refused) FUZZ_CHECK(*refused == *refused_spelled);
  return got;
}

}  // namespace qprio::fuzz
