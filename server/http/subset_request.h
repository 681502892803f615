// The subset members of a prioritize request (POST body and GET query alike): how much of the order runs
// (time_share, confidence with confidence_cycles; time_budget stays a member of the requests themselves)
// and whether this cycle runs everything (full_every, full, full_reason). Validated here, refusals
// naming the field. Pure functions; thread-safe.
#pragma once

#include <httplib.h>
#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace qprio::server {

inline constexpr std::size_t kMinConfidenceCycles = 10;  // = tcp::kMinConfidenceCycles
inline constexpr std::size_t kMaxConfidenceCycles = 1000;
inline constexpr std::uint64_t kMaxFullEvery = 100000;
inline constexpr std::size_t kMaxFullReasonBytes = 200;

struct SubsetFields {
  std::optional<double> time_share;              // 0 < x <= 1: a share of the request's expected seconds
  std::optional<double> confidence;              // 0 < x <= 1: see ProjectService::rank
  std::optional<std::size_t> confidence_cycles;  // 10..1000; empty: tcp::kDefaultConfidenceCycles
  std::optional<std::uint64_t> full_every;       // 0..100000 (0 = never); empty: the project's setting
  bool full = false;                             // run everything now
  std::optional<std::string> full_reason;        // 1..200 bytes of UTF-8, why (with full)
  bool operator==(const SubsetFields&) const = default;
};

// Whether `key` is one of the members above.
bool is_subset_member(std::string_view key) noexcept;
// One member of a body, a non-null value: validated into `fields`; throws ApiError 400 naming it.
void parse_subset_member(std::string_view key, const nlohmann::json& value, SubsetFields& fields);
// Every member above present (and not null) in the body object, in one fixed order.
void parse_subset_members(const nlohmann::json& body, SubsetFields& fields);
// The same from GET query parameters (text values; full is true|false|1|0).
void parse_subset_query(const httplib::Params& params, SubsetFields& fields);
// At most one of time_budget, time_share, confidence: throws ApiError 400 naming the second given (in
// that order) otherwise.
void check_single_subset(const std::optional<double>& time_budget, const SubsetFields& fields);

// PUT .../settings: {"full_every": N}. Unknown members are refused, naming them.
struct SettingsRequest {
  std::uint64_t full_every = 0;
};
SettingsRequest parse_settings_body(std::string_view body);

// GET .../subsets: ?shares=0.1,0.2&cycles=N.
inline constexpr std::size_t kMaxReportShares = 20;
struct SubsetsQuery {
  std::vector<double> shares{0.1, 0.2, 0.3, 0.5};
  std::size_t cycles = 50;
};
SubsetsQuery parse_subsets_query(const httplib::Params& params);

}  // namespace qprio::server
