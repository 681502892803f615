// The prioritize answer is written without a json tree; its bytes must equal nlohmann's dump of the
// object it stands for (the shape documented in docs/API.md), for every kind of name: plain, escaped,
// control bytes, UTF-8 and invalid UTF-8, with and without cycle, budget and shards.
#include "server/http/api_json.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/rl/rng.h"

namespace qprio::server {
namespace {

using nlohmann::json;

// The answer as a json tree, dumped as every other answer is (api_routes' json_response).
std::string reference_rank_json(const std::string& project, const RankResult& r) {
  json answer = {{"project", project}, {"cycle", r.cycle ? json(*r.cycle) : json(nullptr)}, {"model_version", r.model_version}};
  answer["order"] = r.order;
  answer["unknown_tests"] = r.unknown_tests;
  answer["new_tests"] = r.new_tests;
  if (r.selected) answer["selected"] = *r.selected;
  if (r.shards) {
    json shards = json::array();
    for (const auto& s : *r.shards) shards.push_back({{"tests", s.tests}, {"expected_seconds", s.expected_seconds}});
    answer["shards"] = std::move(shards);
  }
  return answer.dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string random_name(rl::Rng& rng) {
  static const std::vector<std::string> pieces = {"org.example.Test", "a", "\"", "\\", "/", "\b", "\f", "\n", "\r", "\t",
                                                  std::string(1, '\0'), "\x01", "\x1f", "\x7f", " ", "\xc3\xa9",
                                                  "\xe2\x82\xac", "\xff", "\xc3", "{}[],:"};
  std::string name;
  const std::size_t n = rng.below(6);
  for (std::size_t k = 0; k < n; ++k) name += pieces[rng.below(pieces.size())];
  return name;
}

TEST(RankJson, EqualsTheDumpOfTheJsonTree) {
  rl::Rng rng(14);
  for (int round = 0; round < 400; ++round) {
    RankResult r;
    if (rng.below(2) == 0) r.cycle = random_name(rng);
    r.model_version = rng.below(3) == 0 ? 0 : rng.below(1'000'000'000);
    const std::size_t n = rng.below(30);
    for (std::size_t k = 0; k < n; ++k) r.order.push_back(random_name(rng));
    for (const auto& t : r.order)
      if (rng.below(4) == 0) r.new_tests.push_back(t);
    r.unknown_tests = r.new_tests.size() + rng.below(3);
    if (rng.below(2) == 0) r.selected = rng.below(n + 1);
    if (rng.below(3) == 0) {
      auto& shards = r.shards.emplace();
      const std::size_t count = 1 + rng.below(4);
      for (std::size_t s = 0; s < count; ++s) {
        RankShard shard;
        const double seconds[] = {0.0, 1.0, 0.1, 1e-7, 123456789.125, 1e21, 2.5};
        shard.expected_seconds = seconds[rng.below(7)] * (1.0 + rng.uniform());
        for (const auto& t : r.order)
          if (rng.below(count) == s) shard.tests.emplace_back(t);
        shards.push_back(std::move(shard));
      }
    }
    const std::string project = rng.below(2) == 0 ? "proj" : random_name(rng);
    ASSERT_EQ(rank_json(project, r), reference_rank_json(project, r)) << round;
  }
}

TEST(RankJson, EmptyOrder) {
  RankResult r;
  EXPECT_EQ(rank_json("p", r), reference_rank_json("p", r));
  EXPECT_EQ(rank_json("p", r), R"({"cycle":null,"model_version":0,"new_tests":[],"order":[],"project":"p","unknown_tests":0})");
}

}  // namespace
}  // namespace qprio::server
