// The Taxi-v3 benchmark (shared by `qprio taxi` and qpriod): its validated hyperparameters, one run, its JSON.
// Thread-safe: every function works on its own arguments; run_taxi_benchmark may run concurrently.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/rl/q_table.h"

namespace qprio::taxi {

// Field names below are the input names (JSON body, query string) and the report's
// `hyperparameters` keys: episodes, alpha, gamma, epsilon, epsilon_decay, epsilon_min, max_steps,
// eval_episodes, seed. The CLI spells them with dashes (--epsilon-decay).
struct TaxiParams {
  std::uint64_t episodes = 10000;      // 1..10,000,000
  double alpha = 0.9;                  // (0, 1]
  double gamma = 0.95;                 // [0, 1]
  double epsilon = 1.0;                // [0, 1]
  double epsilon_decay = 0.9995;       // (0, 1], per episode, multiplicative
  double epsilon_min = 0.01;           // [0, 1]
  std::uint64_t max_steps = 100;       // 1..100,000; also the step cap of every evaluation episode
  std::uint64_t eval_episodes = 100;   // 1..1,000,000 random greedy episodes after training
  std::uint64_t seed = 1;              // 0..2^53-1, so it survives a round trip through JSON doubles
};

// A rejected hyperparameter. `field` is the input name ("" when the whole input is wrong, e.g. a
// body that is not an object); message() is one line naming the field and the allowed values.
struct TaxiParamError {
  std::string field;
  std::string requirement;  // e.g. "a number in (0, 1]"; for an unknown field: the list of known ones
  std::string got;          // the offending value as text, empty when not applicable
  bool unknown_field = false;

  // "epsilon_decay must be a number in (0, 1], got 1.5"; `name` replaces the field, e.g. "--epsilon-decay".
  std::string message() const { return message_for(field); }
  std::string message_for(std::string_view name) const;
};

// The first out-of-range field in declaration order, or nothing when all are valid.
std::optional<TaxiParamError> validate(const TaxiParams& params);

struct TaxiParamsResult {
  TaxiParams params;                    // defaults overridden by the input; meaningful only when ok()
  std::optional<TaxiParamError> error;  // set when the input was rejected
  bool ok() const noexcept { return !error.has_value(); }
};

// From a POST body: a JSON object whose members are all optional. Unknown members, non-numbers,
// non-integers for integer fields and out-of-range values are rejected, naming the field.
TaxiParamsResult parse_taxi_params(const nlohmann::json& body);

// From query-string pairs (already URL-decoded) or CLI values: same names, same rules; a value must
// be the whole text of a number ("0.5", "1e-3"; integers as digits only). A repeated key is an error.
TaxiParamsResult parse_taxi_params(const std::vector<std::pair<std::string, std::string>>& pairs);

// One point of the learning curve: the means over a block of consecutive training episodes.
struct TaxiCurvePoint {
  std::uint64_t episode = 0;  // episodes finished at the end of the block
  double mean_return = 0.0;
  double mean_steps = 0.0;
  double epsilon = 0.0;  // mean exploration rate over the block
};

struct TaxiReport {
  TaxiParams params;
  // Greedy policy from each of the 300 start states (cap max_steps each).
  double success_rate = 0.0;
  double mean_steps = 0.0;
  double optimal_mean_steps = 0.0;  // the model-based optimum over the same 300 starts (13.07)
  double optimal_fraction = 0.0;    // share of starts whose greedy episode takes exactly the optimal steps
  double mean_return = 0.0;
  // Greedy policy over eval_episodes random starts (drawn from the seed).
  double eval_success_rate = 0.0;
  double eval_mean_steps = 0.0;
  // Training.
  std::uint64_t train_steps = 0;
  double train_seconds = 0.0;            // wall clock; the only non-deterministic fields are these two
  double train_steps_per_second = 0.0;
  std::vector<TaxiCurvePoint> learning_curve;  // about 50 points
  rl::QTable q_table;                          // the learned table (not part of the JSON)
};

struct TaxiProgress {
  std::uint64_t episodes_done = 0;
  std::uint64_t episodes_total = 0;
};

// Called from the training thread about 50 times per run (once per learning-curve block).
using TaxiProgressCallback = std::function<void(const TaxiProgress&)>;

// Trains a Q-table with `params` and evaluates its greedy policy. Throws std::invalid_argument with
// validate()'s message when params are out of range. Deterministic for given params except the
// timing fields.
TaxiReport run_taxi_benchmark(const TaxiParams& params, const TaxiProgressCallback& progress = {});

// Exactly the fields of `qprio taxi --json`, including `hyperparameters` keyed by the input names.
nlohmann::json to_json(const TaxiReport& report);
nlohmann::json to_json(const TaxiParams& params);

}  // namespace qprio::taxi
