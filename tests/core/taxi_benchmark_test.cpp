// The Taxi benchmark core: hyperparameter validation and parsing, determinism, optimality, the report.
#include "core/taxi/taxi_benchmark.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>

namespace qprio::taxi {
namespace {

using Pairs = std::vector<std::pair<std::string, std::string>>;

TEST(TaxiParams, DefaultsAreTheSeeds) {
  const TaxiParams p;
  EXPECT_EQ(p.episodes, 10000u);
  EXPECT_DOUBLE_EQ(p.alpha, 0.9);
  EXPECT_DOUBLE_EQ(p.gamma, 0.95);
  EXPECT_DOUBLE_EQ(p.epsilon, 1.0);
  EXPECT_DOUBLE_EQ(p.epsilon_decay, 0.9995);
  EXPECT_DOUBLE_EQ(p.epsilon_min, 0.01);
  EXPECT_EQ(p.max_steps, 100u);
  EXPECT_EQ(p.eval_episodes, 100u);
  EXPECT_FALSE(validate(p).has_value());
}

// One boundary case: the field, a textual value, and whether it must be accepted.
struct Boundary {
  const char* field;
  const char* value;
  bool accepted;
};

const Boundary kBoundaries[] = {
    {"episodes", "1", true},          {"episodes", "10000000", true}, {"episodes", "0", false},
    {"episodes", "10000001", false},  {"episodes", "-1", false},      {"episodes", "2.5", false},
    {"alpha", "1", true},             {"alpha", "0.0001", true},      {"alpha", "0", false},
    {"alpha", "1.0001", false},       {"alpha", "-0.5", false},       {"gamma", "0", true},
    {"gamma", "1", true},             {"gamma", "-0.01", false},      {"gamma", "1.01", false},
    {"epsilon", "0", true},           {"epsilon", "1", true},         {"epsilon", "1.5", false},
    {"epsilon", "-1e-9", false},      {"epsilon_decay", "1", true},   {"epsilon_decay", "0", false},
    {"epsilon_decay", "1.1", false},  {"epsilon_min", "0", true},     {"epsilon_min", "1", true},
    {"epsilon_min", "2", false},      {"max_steps", "1", true},       {"max_steps", "0", false},
    {"max_steps", "100001", false},   {"eval_episodes", "1", true},   {"eval_episodes", "0", false},
    {"eval_episodes", "1000001", false}, {"seed", "0", true},          {"seed", "9007199254740991", true},
    {"seed", "9007199254740992", false}, {"alpha", "nan", false},      {"gamma", "inf", false},
    {"alpha", "abc", false},          {"alpha", "0.5x", false},       {"alpha", "", false},
    {"episodes", " 5", false},        {"seed", "18446744073709551616", false},
};

TEST(TaxiParams, TextBoundariesAreEnforcedAndNamed) {
  for (const Boundary& b : kBoundaries) {
    const TaxiParamsResult r = parse_taxi_params(Pairs{{b.field, b.value}});
    EXPECT_EQ(r.ok(), b.accepted) << b.field << "=" << b.value;
    if (!r.ok()) {
      EXPECT_EQ(r.error->field, b.field);
      const std::string msg = r.error->message();
      EXPECT_EQ(msg.rfind(std::string(b.field) + " must be ", 0), 0u) << msg;
      EXPECT_NE(msg.find(']'), std::string::npos) << msg;  // the allowed range is spelled out
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    }
  }
}

TEST(TaxiParams, MessagesSpellTheRange) {
  auto message = [](const char* field, const char* value) {
    const TaxiParamsResult r = parse_taxi_params(Pairs{{field, value}});
    return r.ok() ? std::string("accepted") : r.error->message();
  };
  EXPECT_EQ(message("episodes", "0"), "episodes must be an integer in [1, 10000000], got 0");
  EXPECT_EQ(message("alpha", "0"), "alpha must be a number in (0, 1], got 0");
  EXPECT_EQ(message("gamma", "2"), "gamma must be a number in [0, 1], got 2");
  EXPECT_EQ(message("epsilon_decay", "x"), "epsilon_decay must be a number in (0, 1], got x");
  const TaxiParamsResult r = parse_taxi_params(Pairs{{"epsilon_decay", "0"}});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error->message_for("--epsilon-decay"), "--epsilon-decay must be a number in (0, 1], got 0");
}

TEST(TaxiParams, TextValuesOverrideDefaults) {
  const TaxiParamsResult r = parse_taxi_params(Pairs{{"episodes", "500"},
                                                     {"alpha", "0.5"},
                                                     {"gamma", "0.99"},
                                                     {"epsilon", "0.8"},
                                                     {"epsilon_decay", "0.999"},
                                                     {"epsilon_min", "0.05"},
                                                     {"max_steps", "200"},
                                                     {"eval_episodes", "10"},
                                                     {"seed", "77"}});
  ASSERT_TRUE(r.ok()) << r.error->message();
  EXPECT_EQ(r.params.episodes, 500u);
  EXPECT_DOUBLE_EQ(r.params.alpha, 0.5);
  EXPECT_DOUBLE_EQ(r.params.gamma, 0.99);
  EXPECT_DOUBLE_EQ(r.params.epsilon, 0.8);
  EXPECT_DOUBLE_EQ(r.params.epsilon_decay, 0.999);
  EXPECT_DOUBLE_EQ(r.params.epsilon_min, 0.05);
  EXPECT_EQ(r.params.max_steps, 200u);
  EXPECT_EQ(r.params.eval_episodes, 10u);
  EXPECT_EQ(r.params.seed, 77u);
}

TEST(TaxiParams, UnknownTextKeyIsRejected) {
  const TaxiParamsResult r = parse_taxi_params(Pairs{{"seed", "1"}, {"learning_rate", "0.5"}});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error->field, "learning_rate");
  EXPECT_TRUE(r.error->unknown_field);
  EXPECT_NE(r.error->message().find("learning_rate"), std::string::npos);
  EXPECT_NE(r.error->message().find("epsilon_decay"), std::string::npos);  // lists what is known
}

TEST(TaxiParams, RepeatedTextKeyIsRejected) {
  const TaxiParamsResult r = parse_taxi_params(Pairs{{"seed", "1"}, {"seed", "2"}});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error->field, "seed");
}

TEST(TaxiParams, JsonBodyOverridesDefaults) {
  const auto body = nlohmann::json::parse(
      R"({"episodes":2000,"alpha":0.5,"gamma":0,"epsilon":1,"epsilon_decay":0.99,"epsilon_min":0,)"
      R"("max_steps":50,"eval_episodes":7,"seed":9007199254740991})");
  const TaxiParamsResult r = parse_taxi_params(body);
  ASSERT_TRUE(r.ok()) << r.error->message();
  EXPECT_EQ(r.params.episodes, 2000u);
  EXPECT_DOUBLE_EQ(r.params.alpha, 0.5);
  EXPECT_DOUBLE_EQ(r.params.gamma, 0.0);
  EXPECT_DOUBLE_EQ(r.params.epsilon, 1.0);
  EXPECT_DOUBLE_EQ(r.params.epsilon_decay, 0.99);
  EXPECT_DOUBLE_EQ(r.params.epsilon_min, 0.0);
  EXPECT_EQ(r.params.max_steps, 50u);
  EXPECT_EQ(r.params.eval_episodes, 7u);
  EXPECT_EQ(r.params.seed, 9007199254740991u);
}

TEST(TaxiParams, EmptyJsonObjectGivesDefaults) {
  const TaxiParamsResult r = parse_taxi_params(nlohmann::json::object());
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(to_json(r.params), to_json(TaxiParams{}));
}

TEST(TaxiParams, JsonRejectionsNameTheField) {
  const std::pair<const char*, const char*> cases[] = {
      {R"({"episodes":0})", "episodes"},        {R"({"episodes":-3})", "episodes"},
      {R"({"episodes":1.5})", "episodes"},      {R"({"episodes":"100"})", "episodes"},
      {R"({"alpha":true})", "alpha"},           {R"({"alpha":null})", "alpha"},
      {R"({"alpha":[0.5]})", "alpha"},          {R"({"gamma":1.5})", "gamma"},
      {R"({"epsilon_decay":0})", "epsilon_decay"}, {R"({"seed":-1})", "seed"},
      {R"({"seed":1e300})", "seed"},            {R"({"max_steps":100001})", "max_steps"},
      {R"({"nonsense":1})", "nonsense"},
  };
  for (const auto& [text, field] : cases) {
    const TaxiParamsResult r = parse_taxi_params(nlohmann::json::parse(text));
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_EQ(r.error->field, field) << text;
    EXPECT_NE(r.error->message().find(field), std::string::npos) << r.error->message();
  }
}

TEST(TaxiParams, JsonIntegralFloatIsAcceptedForIntegerField) {
  const TaxiParamsResult r = parse_taxi_params(nlohmann::json::parse(R"({"episodes":1e4})"));
  ASSERT_TRUE(r.ok()) << r.error->message();
  EXPECT_EQ(r.params.episodes, 10000u);
}

TEST(TaxiParams, JsonBodyThatIsNotAnObjectIsRejected) {
  for (const char* text : {"[]", "3", "\"episodes\"", "null"}) {
    const TaxiParamsResult r = parse_taxi_params(nlohmann::json::parse(text));
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_EQ(r.error->field, "");
    EXPECT_NE(r.error->message().find("object"), std::string::npos);
  }
}

TEST(TaxiParams, ValidateCatchesValuesSetInCode) {
  TaxiParams p;
  p.alpha = std::numeric_limits<double>::quiet_NaN();
  ASSERT_TRUE(validate(p).has_value());
  EXPECT_EQ(validate(p)->field, "alpha");
  p = TaxiParams{};
  p.episodes = 0;
  EXPECT_EQ(validate(p)->field, "episodes");
}

TEST(TaxiBenchmark, OutOfRangeParamsThrow) {
  TaxiParams p;
  p.gamma = 1.5;
  EXPECT_THROW(run_taxi_benchmark(p), std::invalid_argument);
}

TEST(TaxiBenchmark, OptimalOnSeedsOneToTenWithDefaults) {
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    TaxiParams p;
    p.seed = seed;
    const TaxiReport r = run_taxi_benchmark(p);
    EXPECT_EQ(r.success_rate, 1.0) << "seed " << seed;
    EXPECT_GE(r.optimal_fraction, 0.99) << "seed " << seed;
    EXPECT_EQ(r.eval_success_rate, 1.0) << "seed " << seed;
    EXPECT_GE(r.mean_steps, 13.07) << "seed " << seed;  // nobody beats the optimum
    EXPECT_LE(r.mean_steps, 13.07 + 0.05) << "seed " << seed;
    EXPECT_DOUBLE_EQ(r.optimal_mean_steps, 13.07);
    EXPECT_NEAR(r.mean_return, 21.0 - r.mean_steps, 1e-9) << "seed " << seed;  // all succeed, no illegal moves
  }
}

nlohmann::json without_timing(nlohmann::json j) {
  j.erase("train_seconds");
  j.erase("train_steps_per_second");
  return j;
}

TEST(TaxiBenchmark, SameSeedGivesIdenticalTableAndReport) {
  TaxiParams p;
  p.seed = 42;
  p.episodes = 3000;
  const TaxiReport a = run_taxi_benchmark(p);
  const TaxiReport b = run_taxi_benchmark(p);
  EXPECT_EQ(a.q_table, b.q_table);
  EXPECT_EQ(without_timing(to_json(a)), without_timing(to_json(b)));
}

TEST(TaxiBenchmark, DifferentSeedsDiffer) {
  TaxiParams p;
  p.episodes = 3000;
  p.seed = 1;
  const TaxiReport a = run_taxi_benchmark(p);
  p.seed = 2;
  const TaxiReport b = run_taxi_benchmark(p);
  EXPECT_NE(a.q_table, b.q_table);
  EXPECT_NE(a.train_steps, b.train_steps);
  EXPECT_NE(without_timing(to_json(a)).at("learning_curve"), without_timing(to_json(b)).at("learning_curve"));
}

TEST(TaxiBenchmark, TooLittleTrainingIsReportedNotHidden) {
  TaxiParams p;
  p.episodes = 20;
  const TaxiReport r = run_taxi_benchmark(p);
  EXPECT_LT(r.success_rate, 1.0);
  EXPECT_LT(r.optimal_fraction, 0.5);
  EXPECT_GT(r.mean_steps, 13.07);
}

TEST(TaxiBenchmark, LearningCurveHasFiftyBlocksEndingAtTheLastEpisode) {
  const TaxiReport r = run_taxi_benchmark(TaxiParams{});
  ASSERT_EQ(r.learning_curve.size(), 50u);
  EXPECT_EQ(r.learning_curve.front().episode, 200u);
  EXPECT_EQ(r.learning_curve.back().episode, 10000u);
  std::uint64_t steps = 0;
  for (std::size_t i = 0; i < r.learning_curve.size(); ++i) {
    const TaxiCurvePoint& pt = r.learning_curve[i];
    steps += static_cast<std::uint64_t>(std::llround(pt.mean_steps * 200.0));
    if (i > 0) {
      EXPECT_LE(pt.epsilon, r.learning_curve[i - 1].epsilon);
    }
  }
  EXPECT_EQ(steps, r.train_steps);
  // Mean epsilon of the first block: (1 - d^200) / (200 (1 - d)) with d = 0.9995.
  EXPECT_NEAR(r.learning_curve.front().epsilon, (1 - std::pow(0.9995, 200)) / (200 * 0.0005), 1e-9);
  EXPECT_DOUBLE_EQ(r.learning_curve.back().epsilon, 0.01);  // the floor, reached near episode 9210
  EXPECT_GT(r.learning_curve.back().mean_return, r.learning_curve.front().mean_return);
}

TEST(TaxiBenchmark, LearningCurveOfShortOrUnevenRuns) {
  TaxiParams p;
  p.episodes = 7;
  EXPECT_EQ(run_taxi_benchmark(p).learning_curve.size(), 7u);
  p.episodes = 10001;
  const TaxiReport r = run_taxi_benchmark(p);
  EXPECT_LE(r.learning_curve.size(), 51u);
  EXPECT_GE(r.learning_curve.size(), 49u);
  EXPECT_EQ(r.learning_curve.back().episode, 10001u);
}

TEST(TaxiBenchmark, ProgressReportsEachBlockInOrder) {
  TaxiParams p;
  p.episodes = 1000;
  std::vector<TaxiProgress> seen;
  run_taxi_benchmark(p, [&](const TaxiProgress& pr) { seen.push_back(pr); });
  ASSERT_EQ(seen.size(), 50u);
  for (std::size_t i = 0; i < seen.size(); ++i) {
    EXPECT_EQ(seen[i].episodes_done, (i + 1) * 20);
    EXPECT_EQ(seen[i].episodes_total, 1000u);
  }
}

TEST(TaxiBenchmark, JsonHasExactlyTheDocumentedFields) {
  TaxiParams p;
  p.episodes = 500;
  p.seed = 5;
  const nlohmann::json j = to_json(run_taxi_benchmark(p));
  const std::set<std::string> expected = {
      "episodes",          "success_rate",   "mean_steps",        "optimal_mean_steps", "optimal_fraction",
      "mean_return",       "eval_episodes",  "eval_success_rate", "eval_mean_steps",    "train_steps",
      "train_seconds",     "train_steps_per_second", "learning_curve", "hyperparameters"};
  std::set<std::string> got;
  for (const auto& [key, value] : j.items()) got.insert(key);
  EXPECT_EQ(got, expected);
  EXPECT_EQ(j.at("episodes"), 500);
  EXPECT_EQ(j.at("hyperparameters"), to_json(p));
  const std::set<std::string> hyper = {"episodes",    "alpha",     "gamma",         "epsilon", "epsilon_decay",
                                       "epsilon_min", "max_steps", "eval_episodes", "seed"};
  std::set<std::string> got_hyper;
  for (const auto& [key, value] : j.at("hyperparameters").items()) got_hyper.insert(key);
  EXPECT_EQ(got_hyper, hyper);
  // The hyperparameters read back through the input parser give the same run.
  const TaxiParamsResult back = parse_taxi_params(j.at("hyperparameters"));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(to_json(back.params), to_json(p));
}

}  // namespace
}  // namespace qprio::taxi
