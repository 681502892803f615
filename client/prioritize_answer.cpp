#include "client/prioritize_answer.h"

#include <algorithm>
#include <unordered_set>

#include "client/api_client.h"

namespace qprio::client {

std::vector<std::string> checked_order(const nlohmann::json& answer, const std::vector<std::string>* listed) {
  if (!answer.is_object() || !answer.contains("order") || !answer["order"].is_array())
    throw ApiCallError("qprio server's answer has no \"order\" array", 200);
  std::vector<std::string> order;
  order.reserve(answer["order"].size());
  for (const nlohmann::json& item : answer["order"]) {
    if (!item.is_string()) throw ApiCallError("qprio server's \"order\" holds a non-string entry", 200);
    order.push_back(item.get<std::string>());
  }
  if (listed != nullptr) {
    std::vector<std::string> a = order, b = *listed;
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    if (a != b) throw ApiCallError("qprio server's order is not a permutation of the listed tests", 200);
  }
  return order;
}

std::vector<std::string> checked_shard(const nlohmann::json& answer, const std::vector<std::string>& order,
                                       std::size_t n, std::size_t k) {
  if (!answer.contains("shards") || !answer["shards"].is_array() || answer["shards"].size() != n)
    throw ApiCallError("qprio server's answer has no \"shards\" array of " + std::to_string(n) +
                           " entries (a qpriod older than shards?)",
                       200);
  const std::unordered_set<std::string> in_order(order.begin(), order.end());
  std::unordered_set<std::string> dealt;
  std::vector<std::string> mine;
  for (std::size_t i = 0; i < n; ++i) {
    const nlohmann::json& shard = answer["shards"][i];
    if (!shard.is_object() || !shard.contains("tests") || !shard["tests"].is_array())
      throw ApiCallError("qprio server's shard " + std::to_string(i + 1) + " has no \"tests\" array", 200);
    for (const nlohmann::json& item : shard["tests"]) {
      if (!item.is_string()) throw ApiCallError("qprio server's shards hold a non-string entry", 200);
      const std::string& test = item.get_ref<const std::string&>();
      if (!in_order.count(test) || !dealt.insert(test).second)
        throw ApiCallError("qprio server's shards are not a split of its order", 200);
      if (i == k) mine.push_back(test);
    }
  }
  return mine;
}

}  // namespace qprio::client
