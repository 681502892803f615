// PrioritizeAnswer: qpriod's answer to a prioritize call, checked before the CLI trusts it: the order
// (strings, and exactly the listed tests when a list was given) and a job's shard (a split of that
// order). Anything else is an ApiCallError, which the caller turns into its documented fallback.
// Pure functions; safe from any thread.
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <string>
#include <vector>

namespace qprio::client {

// The answer's "order", checked: strings only, and a permutation of `listed` when it is not null.
std::vector<std::string> checked_order(const nlohmann::json& answer, const std::vector<std::string>* listed);

// The tests of shard `k` (0-based) of `n` in the answer, checked: exactly n shards of strings, none
// twice, all of them from the order.
std::vector<std::string> checked_shard(const nlohmann::json& answer, const std::vector<std::string>& order,
                                       std::size_t n, std::size_t k);

}  // namespace qprio::client
