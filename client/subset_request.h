// SubsetRequest: what part of a suite a prioritize call asks qpriod to run, from the text CI users
// write (`--time-budget 10m` or `20%`, `--confidence 90%` or `0.9`, `--full-every 5`, QPRIO_FULL=1 or
// "[qprio full]" in the commit message), as the request fields of docs/API.md; and the one line that
// says what the answer selected. qpriod decides the selection (order[:selected] runs); nothing here
// fills a budget. Pure functions; safe from any thread.
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace qprio::client {

inline constexpr long long kMaxFullEvery = 100000;  // qpriod's bound for "full_every"

struct SubsetRequest {
  std::optional<double> time_budget;       // seconds, >= 0
  std::optional<double> time_share;        // (0, 1]
  std::optional<double> confidence;        // (0, 1]
  std::optional<long long> full_every;     // 0..kMaxFullEvery (0: never)
  std::optional<std::string> full_reason;  // set: run everything now ("full": true)

  // A subset was asked for: the answer must say what it selected.
  bool any_subset() const noexcept { return time_budget || time_share || confidence; }
};

// A share in (0, 1]: "20%" (0 < N <= 100), or with `allow_fraction` also "0.2". nullopt otherwise.
std::optional<double> parse_share(std::string_view text, bool allow_fraction) noexcept;

// --time-budget: a duration ("90s", "10m", "0": seconds) or a share of the expected time ("20%").
struct TimeBudgetText {
  std::optional<double> seconds;
  std::optional<double> share;
};
std::optional<TimeBudgetText> parse_time_budget(std::string_view text) noexcept;

// --full-every: an integer 0..kMaxFullEvery.
std::optional<long long> parse_full_every(std::string_view text) noexcept;

// Why this run must be a full one, or nullopt: QPRIO_FULL set to 1/true/yes (`qprio_full`, the
// variable's value or null when unset) or the commit message holding "[qprio full]".
std::optional<std::string> full_run_reason(const char* qprio_full, const std::optional<std::string>& commit_message);

// The request fields: "time_budget" (times `budget_scale`, the shard count: a sharded budget is each
// job's), "time_share", "confidence", "full_every", "full" and "full_reason".
nlohmann::json subset_fields(const SubsetRequest& request, std::size_t budget_scale = 1);

// How many tests of `order_size` run: the answer's "selected" (clamped; never 0 of a non-empty order),
// or nullopt when the answer has none.
std::optional<std::size_t> answered_selection(const nlohmann::json& answer, std::size_t order_size) noexcept;

// One line (without "qprio: ") saying what the answer's "subset", "full_run", "full_run_reason" and
// "reason" said, e.g. "confidence 90% over 50 failing cycles -> 23% of the expected time, 41 of 400
// tests" or "full run: every 5th cycle runs everything (400 tests)"; empty when the answer selected
// nothing on purpose to report (no subset asked for, no full run). `unit` is "tests" or "test files".
std::string describe_selection(const SubsetRequest& request, const nlohmann::json& answer, std::size_t selected,
                               std::size_t total, std::string_view unit = "tests");

}  // namespace qprio::client
