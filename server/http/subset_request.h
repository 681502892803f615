// The subset members of a prioritize request (SubsetFields, server/service/requests.h), in a POST body
// and a GET query alike: how much of the order runs (time_share, confidence with confidence_cycles;
// time_budget stays a member of the requests themselves) and whether this cycle runs everything
// (full_every, full, full_reason). Refusals name the field. Pure functions; thread-safe.
#pragma once

#include <httplib.h>

#include <cstddef>
#include <optional>
#include <string_view>

#include "server/http/json_fields.h"
#include "server/service/requests.h"

namespace qprio::server {

// The members, in the order a body's refusals are answered.
inline constexpr std::size_t kSubsetMembers = 6;
// The position of `key` among them; kSubsetMembers when it is none of them.
std::size_t subset_member_index(std::string_view key) noexcept;
// Member `member` of a body (a value at depth 2; null: absent) read into `fields`.
Refusal read_subset_member(JsonReader& in, std::size_t member, ondemand::value& value, SubsetFields& fields);
// The same members as GET query parameters (text values; full is true|false|1|0); throws ApiError 400.
void parse_subset_query(const httplib::Params& params, SubsetFields& fields);
// At most one of time_budget, time_share, confidence: throws ApiError 400 naming the second given (in
// that order) otherwise.
void check_single_subset(const std::optional<double>& time_budget, const SubsetFields& fields);

}  // namespace qprio::server
