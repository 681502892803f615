// The requests ProjectService takes, as plain values: a cycle to record, a prioritize call (with a list
// of tests, or over the project's recent tests), the subset a prioritize call asks for, a settings
// change and a subsets report query. Whoever builds them (the HTTP layer parses bodies and queries into
// them) checks each field's rules (server/service/validation.h); the service reads them as given, except
// that it treats changed_files as a set (canonical_changed_files). No transport in here.
// Plain values; thread-safe to share when not modified.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/tcp/result.h"
#include "core/util/name_list.h"

namespace qprio::server {

inline constexpr std::size_t kMinConfidenceCycles = 10;  // = tcp::kMinConfidenceCycles
inline constexpr std::size_t kMaxConfidenceCycles = 1000;
inline constexpr std::uint64_t kMaxFullEvery = 100000;
inline constexpr std::size_t kMaxFullReasonBytes = 200;

// How much of a prioritize order runs beyond a time budget (time_share, confidence with
// confidence_cycles) and whether this cycle runs everything (full_every, full, full_reason).
struct SubsetFields {
  std::optional<double> time_share;              // 0 < x <= 1: a share of the request's expected seconds
  std::optional<double> confidence;              // 0 < x <= 1: see ProjectService::rank
  std::optional<std::size_t> confidence_cycles;  // 10..1000; empty: tcp::kDefaultConfidenceCycles
  std::optional<std::uint64_t> full_every;       // 0..100000 (0 = never); empty: the project's setting
  bool full = false;                             // run everything now
  std::optional<std::string> full_reason;        // 1..200 bytes of UTF-8, why (with full)
  bool operator==(const SubsetFields&) const = default;
};

struct CycleRequest {
  std::string cycle;
  std::vector<tcp::TestResult> results;
  std::optional<std::string> revision;  // the commit the cycle tested (1..256 bytes), part of the content
  // The files the cycle's change touched, part of the content (as a set: order and repeats do not
  // count); empty when the POST gave none (then those of the served order for the cycle id count).
  std::vector<std::string> changed_files;
  // The order the tests actually ran (distinct ids, each the test of a result), part of the content when
  // given. Empty: not given (an empty array says nothing either), the served or model order is scored.
  std::vector<std::string> executed_order;
};

struct PrioritizeRequest {
  util::NameList tests;  // distinct, in the order given (later duplicates dropped)
  std::optional<std::string> cycle;
  std::optional<double> time_budget;
  std::optional<std::size_t> shards;  // 1..tcp::kMaxShards: also deal the order out to this many jobs
  // The files the change under test touched (as a set); kept with the served order when `cycle` is
  // given. Empty: none given.
  std::vector<std::string> changed_files;
  SubsetFields subset;  // time_share, confidence, full runs (at most one of time_budget, time_share, confidence)
};

// GET prioritize: the order of the project's recent tests.
struct PrioritizeQuery {
  std::optional<std::string> cycle;
  std::optional<double> time_budget;
  std::optional<std::size_t> limit;
  std::optional<std::size_t> shards;
  SubsetFields subset;
};

// PUT .../settings.
struct SettingsRequest {
  std::uint64_t full_every = 0;
};

// GET .../subsets: what subsets of these shares of the expected time would have caught over the newest
// `cycles` failing cycles.
inline constexpr std::size_t kMaxReportShares = 20;
struct SubsetsQuery {
  std::vector<double> shares{0.1, 0.2, 0.3, 0.5};
  std::size_t cycles = 50;
};

// A list of changed files as the service holds it: sorted by bytes, duplicates merged.
void canonical_changed_files(std::vector<std::string>& files);
// Whether `files` is in that form already.
bool is_canonical_changed_files(const std::vector<std::string>& files) noexcept;

}  // namespace qprio::server
