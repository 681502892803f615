// The model-based Taxi-v3 solver against the exact optimum in ../shared/taxi.
#include "core/taxi/taxi_solver.h"

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <vector>

#include <nlohmann/json.hpp>

#include "tests/support/paths.h"

namespace qprio::taxi {
namespace {

nlohmann::json optimal_reference() {
  std::ifstream in(testing::shared_file("taxi/taxi_v3_reference.json"));
  if (!in) throw std::runtime_error("cannot open taxi_v3_reference.json");
  return nlohmann::json::parse(in).at("optimal");
}

// Computed once for the whole executable: both are immutable.
class TaxiSolverTest : public ::testing::Test {
 protected:
  const nlohmann::json& ref() const {
    static const nlohmann::json value = optimal_reference();
    return value;
  }
  const TaxiSolution& solution() const {
    static const TaxiSolution value = solve_taxi(TaxiEnv{});
    return value;
  }
};

TEST_F(TaxiSolverTest, InitialStateStatisticsAreExact) {
  const TaxiEnv env;
  long total = 0;
  for (std::size_t s : env.initial_states()) total += solution().steps[s];
  EXPECT_EQ(total, 3921);  // 13.07 * 300, exactly
  EXPECT_DOUBLE_EQ(solution().mean_initial_steps, 13.07);
  EXPECT_EQ(solution().min_initial_steps, 6);
  EXPECT_EQ(solution().max_initial_steps, 18);
  const auto& stats = ref().at("initial_state_stats");
  EXPECT_DOUBLE_EQ(solution().mean_initial_steps, stats.at("mean_steps").get<double>());
  EXPECT_EQ(solution().min_initial_steps, stats.at("min_steps").get<int>());
  EXPECT_EQ(solution().max_initial_steps, stats.at("max_steps").get<int>());
}

TEST_F(TaxiSolverTest, StepsPerInitialStateMatchReference) {
  const auto states = ref().at("initial_states").get<std::vector<std::size_t>>();
  const auto steps = ref().at("steps_per_initial_state").get<std::vector<int>>();
  ASSERT_EQ(states.size(), 300u);
  ASSERT_EQ(steps.size(), 300u);
  for (std::size_t i = 0; i < states.size(); ++i) EXPECT_EQ(solution().steps[states[i]], steps[i]) << states[i];
}

TEST_F(TaxiSolverTest, StepsAndReturnForEveryStateMatchReference) {
  const auto steps = ref().at("steps_all_states").get<std::vector<int>>();
  const auto returns = ref().at("return_all_states").get<std::vector<int>>();
  ASSERT_EQ(steps.size(), TaxiEnv::kNumStates);
  ASSERT_EQ(returns.size(), TaxiEnv::kNumStates);
  for (std::size_t s = 0; s < TaxiEnv::kNumStates; ++s) {
    EXPECT_EQ(solution().steps[s], steps[s]) << s;
    EXPECT_EQ(solution().best_return[s], returns[s]) << s;
  }
}

TEST_F(TaxiSolverTest, HistogramMatchesReference) {
  const TaxiEnv env;
  std::map<std::string, int> histogram;
  for (std::size_t s : env.initial_states()) ++histogram[std::to_string(solution().steps[s])];
  const auto expected = ref().at("initial_state_stats").at("steps_histogram").get<std::map<std::string, int>>();
  EXPECT_EQ(histogram, expected);
}

}  // namespace
}  // namespace qprio::taxi
