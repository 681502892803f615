// Conformance of TaxiEnv to Gymnasium's Taxi-v3, state by state, against ../shared/taxi.
#include "core/taxi/taxi_env.h"

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tests/support/paths.h"

namespace qprio::taxi {
namespace {

const nlohmann::json& reference() {
  static const nlohmann::json ref = [] {
    std::ifstream in(testing::shared_file("taxi/taxi_v3_reference.json"));
    if (!in) throw std::runtime_error("cannot open taxi_v3_reference.json");
    return nlohmann::json::parse(in);
  }();
  return ref;
}

TEST(TaxiEnv, ReferenceFileDescribesTaxiV3) {
  const auto& ref = reference();
  EXPECT_EQ(ref.at("env_id"), "Taxi-v3");
  EXPECT_EQ(ref.at("num_states").get<std::size_t>(), TaxiEnv::kNumStates);
  EXPECT_EQ(ref.at("num_actions").get<std::size_t>(), TaxiEnv::kNumActions);
}

TEST(TaxiEnv, MapMatchesReference) {
  const auto& map = reference().at("map");
  ASSERT_EQ(map.size(), TaxiEnv::kMap.size());
  for (std::size_t i = 0; i < map.size(); ++i) EXPECT_EQ(map[i].get<std::string>(), TaxiEnv::kMap[i]) << i;
}

TEST(TaxiEnv, EncodingMatchesDecodedStates) {
  const auto& decoded = reference().at("decoded_states");
  ASSERT_EQ(decoded.size(), TaxiEnv::kNumStates);
  for (std::size_t s = 0; s < TaxiEnv::kNumStates; ++s) {
    const TaxiState t = TaxiEnv::decode(s);
    EXPECT_EQ(t.row, decoded[s][0].get<int>()) << s;
    EXPECT_EQ(t.col, decoded[s][1].get<int>()) << s;
    EXPECT_EQ(t.passenger, decoded[s][2].get<int>()) << s;
    EXPECT_EQ(t.destination, decoded[s][3].get<int>()) << s;
    EXPECT_EQ(TaxiEnv::encode(t), s);
  }
}

TEST(TaxiEnv, AllTransitionsMatchReference) {
  const TaxiEnv env;
  const auto& transitions = reference().at("transitions");
  ASSERT_EQ(transitions.size(), TaxiEnv::kNumStates);
  int mismatches = 0;
  for (std::size_t s = 0; s < TaxiEnv::kNumStates; ++s) {
    ASSERT_EQ(transitions[s].size(), TaxiEnv::kNumActions);
    for (std::size_t a = 0; a < TaxiEnv::kNumActions; ++a) {
      const auto& expected = transitions[s][a];
      const rl::StepResult got = env.step(s, a);
      const bool same = got.next_state == expected[0].get<std::size_t>() &&
                        got.reward == expected[1].get<double>() && got.terminated == expected[2].get<bool>();
      if (!same && ++mismatches <= 10)
        ADD_FAILURE() << "state " << s << " action " << a << ": got (" << got.next_state << ", " << got.reward
                      << ", " << got.terminated << "), expected " << expected.dump();
    }
  }
  EXPECT_EQ(mismatches, 0);
}

TEST(TaxiEnv, OnlyTheFourSuccessfulDropoffsTerminate) {
  const TaxiEnv env;
  std::set<std::size_t> post_success;
  int terminal = 0;
  for (std::size_t s = 0; s < TaxiEnv::kNumStates; ++s)
    for (std::size_t a = 0; a < TaxiEnv::kNumActions; ++a) {
      const auto r = env.step(s, a);
      if (r.terminated) {
        ++terminal;
        EXPECT_EQ(a, static_cast<std::size_t>(dropoff));
        EXPECT_EQ(r.reward, 20.0);
        post_success.insert(r.next_state);
      }
    }
  EXPECT_EQ(terminal, 4);
  const auto expected = reference().at("reachable").at("terminal_next_states").get<std::set<std::size_t>>();
  EXPECT_EQ(post_success, expected);
}

TEST(TaxiEnv, ActionMaskMatchesReference) {
  const TaxiEnv env;
  const auto& masks = reference().at("action_mask");
  ASSERT_EQ(masks.size(), TaxiEnv::kNumStates);
  for (std::size_t s = 0; s < TaxiEnv::kNumStates; ++s) {
    const auto mask = env.action_mask(s);
    for (std::size_t a = 0; a < TaxiEnv::kNumActions; ++a)
      EXPECT_EQ(static_cast<int>(mask[a]), masks[s][a].get<int>()) << "state " << s << " action " << a;
  }
}

TEST(TaxiEnv, InitialStatesMatchReference) {
  const TaxiEnv env;
  const auto& dist = reference().at("initial_state_distribution");
  const auto expected = dist.at("states").get<std::vector<std::size_t>>();
  ASSERT_EQ(expected.size(), TaxiEnv::kNumInitialStates);
  const std::vector<std::size_t> got(env.initial_states().begin(), env.initial_states().end());
  EXPECT_EQ(got, expected);
  for (const auto& p : dist.at("probs")) EXPECT_DOUBLE_EQ(p.get<double>(), 1.0 / 300.0);
}

TEST(TaxiEnv, ResetDrawsEveryInitialStateAndNothingElse) {
  const TaxiEnv env;
  const std::set<std::size_t> allowed(env.initial_states().begin(), env.initial_states().end());
  std::vector<int> counts(TaxiEnv::kNumStates, 0);
  rl::Rng rng(3);
  constexpr int kDraws = 60000;
  for (int i = 0; i < kDraws; ++i) {
    const std::size_t s = env.reset(rng);
    ASSERT_TRUE(allowed.count(s)) << s;
    ++counts[s];
  }
  for (std::size_t s : allowed) {
    EXPECT_GT(counts[s], 120) << s;  // expected 200 each; 5.7 standard deviations below
    EXPECT_LT(counts[s], 280) << s;
  }
}

TEST(TaxiEnv, RewardCountsMatchReference) {
  const TaxiEnv env;
  std::map<int, int> counts;
  for (std::size_t s = 0; s < TaxiEnv::kNumStates; ++s)
    for (std::size_t a = 0; a < TaxiEnv::kNumActions; ++a) ++counts[static_cast<int>(env.step(s, a).reward)];
  const auto& expected = reference().at("rewards").at("counts_over_table");
  EXPECT_EQ(counts.size(), expected.size());
  for (const auto& [reward, count] : expected.items()) EXPECT_EQ(counts[std::stoi(reward)], count.get<int>()) << reward;
}

}  // namespace
}  // namespace qprio::taxi
