// SubsetsReport: the observation report of GET /api/v1/projects/{project}/subsets (docs/API.md) as
// the small table `qprio subsets` prints: for each share of the expected time, and for the confidence
// targets, what such a subset would have caught over the project's last failing cycles. Pure
// functions; safe from any thread.
#pragma once

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace qprio::client {

inline constexpr std::size_t kMaxSubsetShares = 20;  // qpriod's bound for ?shares=

// "0.1,0.2,50%": each share in (0, 1] ("N%" or a fraction), at most kMaxSubsetShares; nullopt otherwise.
std::optional<std::vector<double>> parse_share_list(std::string_view text);

// The table: a header line, one row per share, one per confidence target. Throws std::invalid_argument
// when the answer is not the report's shape.
std::string subsets_table(const nlohmann::json& report);

}  // namespace qprio::client
