#include "core/taxi/taxi_benchmark.h"

#include <charconv>
#include <chrono>
#include <cmath>
#include <set>
#include <stdexcept>
#include <system_error>

#include "core/rl/q_learning.h"
#include "core/rl/rng.h"
#include "core/taxi/taxi_env.h"
#include "core/taxi/taxi_solver.h"

namespace qprio::taxi {

namespace {

constexpr std::size_t kCurvePoints = 50;
constexpr std::uint64_t kMaxSeed = (std::uint64_t{1} << 53) - 1;

// One hyperparameter: its input name, where it lives, and what it accepts.
struct FieldSpec {
  const char* name;
  std::uint64_t TaxiParams::*integer = nullptr;  // set for integer fields
  double TaxiParams::*real = nullptr;            // set for real fields
  std::uint64_t int_min = 0, int_max = 0;
  double real_min = 0.0, real_max = 1.0;
  bool min_open = false;  // real fields: the lower bound itself is excluded
};

const std::vector<FieldSpec>& field_specs() {
  static const std::vector<FieldSpec> specs = {
      {"episodes", &TaxiParams::episodes, nullptr, 1, 10'000'000},
      {"alpha", nullptr, &TaxiParams::alpha, 0, 0, 0.0, 1.0, true},
      {"gamma", nullptr, &TaxiParams::gamma, 0, 0, 0.0, 1.0, false},
      {"epsilon", nullptr, &TaxiParams::epsilon, 0, 0, 0.0, 1.0, false},
      {"epsilon_decay", nullptr, &TaxiParams::epsilon_decay, 0, 0, 0.0, 1.0, true},
      {"epsilon_min", nullptr, &TaxiParams::epsilon_min, 0, 0, 0.0, 1.0, false},
      {"max_steps", &TaxiParams::max_steps, nullptr, 1, 100'000},
      {"eval_episodes", &TaxiParams::eval_episodes, nullptr, 1, 1'000'000},
      {"seed", &TaxiParams::seed, nullptr, 0, kMaxSeed},
  };
  return specs;
}

const FieldSpec* find_spec(std::string_view name) {
  for (const FieldSpec& spec : field_specs())
    if (name == spec.name) return &spec;
  return nullptr;
}

std::string format_real(double v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

std::string requirement(const FieldSpec& spec) {
  if (spec.integer)
    return "an integer in [" + std::to_string(spec.int_min) + ", " + std::to_string(spec.int_max) + "]";
  return std::string("a number in ") + (spec.min_open ? "(" : "[") + format_real(spec.real_min) + ", " +
         format_real(spec.real_max) + "]";
}

std::string known_fields() {
  std::string out;
  for (const FieldSpec& spec : field_specs()) {
    if (!out.empty()) out += ", ";
    out += spec.name;
  }
  return out;
}

// Keeps an error message on one short line whatever the client sent.
std::string printable(std::string_view text) {
  constexpr std::size_t kMax = 40;
  std::string out;
  for (char c : text.substr(0, kMax)) out += (c >= 0x20 && c < 0x7f) ? c : '?';
  if (text.size() > kMax) out += "...";
  return out;
}

TaxiParamError range_error(const FieldSpec& spec, std::string got) {
  return TaxiParamError{spec.name, requirement(spec), printable(got), false};
}

bool in_range(const FieldSpec& spec, double v) {
  if (!std::isfinite(v)) return false;
  const bool above = spec.min_open ? v > spec.real_min : v >= spec.real_min;
  return above && v <= spec.real_max;
}

bool in_range(const FieldSpec& spec, std::uint64_t v) { return v >= spec.int_min && v <= spec.int_max; }

std::optional<TaxiParamError> set_integer(TaxiParams& p, const FieldSpec& spec, std::uint64_t v,
                                          const std::string& got) {
  if (!in_range(spec, v)) return range_error(spec, got);
  p.*spec.integer = v;
  return std::nullopt;
}

std::optional<TaxiParamError> set_real(TaxiParams& p, const FieldSpec& spec, double v, const std::string& got) {
  if (!in_range(spec, v)) return range_error(spec, got);
  p.*spec.real = v;
  return std::nullopt;
}

std::optional<TaxiParamError> set_from_json(TaxiParams& p, const FieldSpec& spec, const nlohmann::json& v) {
  const std::string got = v.dump();
  if (!v.is_number()) return range_error(spec, got);
  if (spec.real) return set_real(p, spec, v.get<double>(), got);
  if (v.is_number_unsigned()) return set_integer(p, spec, v.get<std::uint64_t>(), got);
  if (v.is_number_integer()) return range_error(spec, got);  // negative
  // A float is accepted for an integer field only when it is an exact integer (10000.0, 1e4).
  const double d = v.get<double>();
  if (!std::isfinite(d) || d < 0 || d != std::floor(d) || d > static_cast<double>(kMaxSeed))
    return range_error(spec, got);
  return set_integer(p, spec, static_cast<std::uint64_t>(d), got);
}

std::optional<TaxiParamError> set_from_text(TaxiParams& p, const FieldSpec& spec, const std::string& text) {
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (spec.integer) {
    std::uint64_t v = 0;
    const auto res = std::from_chars(first, last, v);
    if (text.empty() || res.ec != std::errc() || res.ptr != last) return range_error(spec, text);
    return set_integer(p, spec, v, text);
  }
  double v = 0;
  const auto res = std::from_chars(first, last, v);
  if (text.empty() || res.ec != std::errc() || res.ptr != last) return range_error(spec, text);
  return set_real(p, spec, v, text);
}

TaxiParamError unknown_field(std::string_view name) {
  return TaxiParamError{printable(name), "one of " + known_fields(), "", true};
}

}  // namespace

std::string TaxiParamError::message_for(std::string_view name) const {
  if (unknown_field) return "unknown field '" + std::string(name) + "', expected " + requirement;
  std::string out = name.empty() ? requirement : std::string(name) + " must be " + requirement;
  if (!got.empty()) out += ", got " + got;
  return out;
}

std::optional<TaxiParamError> validate(const TaxiParams& params) {
  for (const FieldSpec& spec : field_specs()) {
    if (spec.integer) {
      const std::uint64_t v = params.*spec.integer;
      if (!in_range(spec, v)) return range_error(spec, std::to_string(v));
    } else {
      const double v = params.*spec.real;
      if (!in_range(spec, v)) return range_error(spec, format_real(v));
    }
  }
  return std::nullopt;
}

TaxiParamsResult parse_taxi_params(const nlohmann::json& body) {
  TaxiParamsResult result;
  if (!body.is_object()) {
    result.error = TaxiParamError{"", "the body must be a JSON object", printable(body.dump()), false};
    return result;
  }
  for (const auto& [key, value] : body.items()) {
    const FieldSpec* spec = find_spec(key);
    if (!spec) {
      result.error = unknown_field(key);
      return result;
    }
    if (auto err = set_from_json(result.params, *spec, value)) {
      result.error = std::move(err);
      return result;
    }
  }
  return result;
}

TaxiParamsResult parse_taxi_params(const std::vector<std::pair<std::string, std::string>>& pairs) {
  TaxiParamsResult result;
  std::set<std::string_view> seen;
  for (const auto& [key, value] : pairs) {
    const FieldSpec* spec = find_spec(key);
    if (!spec) {
      result.error = unknown_field(key);
      return result;
    }
    if (!seen.insert(spec->name).second) {
      result.error = TaxiParamError{spec->name, "given at most once", "", false};
      return result;
    }
    if (auto err = set_from_text(result.params, *spec, value)) {
      result.error = std::move(err);
      return result;
    }
  }
  return result;
}

namespace {

struct GreedyEpisode {
  std::size_t steps = 0;
  double total_return = 0.0;
  bool terminated = false;
};

GreedyEpisode run_greedy(const TaxiEnv& env, const rl::QTable& q, std::size_t start, std::size_t cap) {
  GreedyEpisode out;
  std::size_t s = start;
  while (out.steps < cap) {
    const rl::StepResult r = env.step(s, q.greedy(s));
    ++out.steps;
    out.total_return += r.reward;
    if (r.terminated) {
      out.terminated = true;
      break;
    }
    s = r.next_state;
  }
  return out;
}

const TaxiEnv& shared_env() {
  static const TaxiEnv env;
  return env;
}

const TaxiSolution& shared_solution() {
  static const TaxiSolution solution = solve_taxi(shared_env());
  return solution;
}

}  // namespace

TaxiReport run_taxi_benchmark(const TaxiParams& params, const TaxiProgressCallback& progress) {
  if (auto err = validate(params)) throw std::invalid_argument(err->message());
  const TaxiEnv& env = shared_env();
  const TaxiSolution& solution = shared_solution();

  TaxiReport report;
  report.params = params;
  report.q_table = rl::QTable(env.num_states(), env.num_actions());

  const rl::QLearningParams learning{params.alpha,         params.gamma,       params.epsilon,
                                     params.epsilon_decay, params.epsilon_min, params.max_steps};
  const std::size_t episodes = params.episodes;
  const std::size_t block = (episodes + kCurvePoints - 1) / kCurvePoints;
  report.learning_curve.reserve((episodes + block - 1) / block);
  auto observer = [&](const rl::TrainingBlock& b) {
    const double n = static_cast<double>(b.episodes);
    report.learning_curve.push_back(TaxiCurvePoint{b.episodes_done, b.total_return / n,
                                                   static_cast<double>(b.steps) / n, b.epsilon_sum / n});
    if (progress) progress(TaxiProgress{b.episodes_done, params.episodes});
  };

  rl::Rng rng(params.seed);
  const auto start = std::chrono::steady_clock::now();
  const rl::TrainingTotals totals = rl::train(env, report.q_table, learning, episodes, rng, block, observer);
  const auto stop = std::chrono::steady_clock::now();
  report.train_steps = totals.steps;
  report.train_seconds = std::chrono::duration<double>(stop - start).count();
  report.train_steps_per_second =
      report.train_seconds > 0 ? static_cast<double>(totals.steps) / report.train_seconds : 0.0;

  // Every start state once: the deterministic part of the evaluation.
  std::size_t successes = 0, optimal = 0, steps = 0;
  double total_return = 0.0;
  for (std::size_t s : env.initial_states()) {
    const GreedyEpisode e = run_greedy(env, report.q_table, s, params.max_steps);
    successes += e.terminated ? 1 : 0;
    optimal += (e.terminated && static_cast<int>(e.steps) == solution.steps[s]) ? 1 : 0;
    steps += e.steps;
    total_return += e.total_return;
  }
  const double starts = static_cast<double>(env.initial_states().size());
  report.success_rate = static_cast<double>(successes) / starts;
  report.optimal_fraction = static_cast<double>(optimal) / starts;
  report.mean_steps = static_cast<double>(steps) / starts;
  report.mean_return = total_return / starts;
  report.optimal_mean_steps = solution.mean_initial_steps;

  // Random starts, as the seed's test loop drew them; a stream of its own so that it does not
  // depend on how many numbers training consumed.
  constexpr std::uint64_t kEvaluationStream = 1;
  rl::Rng eval_rng(rl::derive_seed(params.seed, kEvaluationStream));
  std::size_t eval_successes = 0, eval_steps = 0;
  for (std::uint64_t i = 0; i < params.eval_episodes; ++i) {
    const GreedyEpisode e = run_greedy(env, report.q_table, env.reset(eval_rng), params.max_steps);
    eval_successes += e.terminated ? 1 : 0;
    eval_steps += e.steps;
  }
  const double evals = static_cast<double>(params.eval_episodes);
  report.eval_success_rate = static_cast<double>(eval_successes) / evals;
  report.eval_mean_steps = static_cast<double>(eval_steps) / evals;
  return report;
}

nlohmann::json to_json(const TaxiParams& p) {
  return nlohmann::json{{"episodes", p.episodes},
                        {"alpha", p.alpha},
                        {"gamma", p.gamma},
                        {"epsilon", p.epsilon},
                        {"epsilon_decay", p.epsilon_decay},
                        {"epsilon_min", p.epsilon_min},
                        {"max_steps", p.max_steps},
                        {"eval_episodes", p.eval_episodes},
                        {"seed", p.seed}};
}

nlohmann::json to_json(const TaxiReport& r) {
  nlohmann::json curve = nlohmann::json::array();
  for (const TaxiCurvePoint& pt : r.learning_curve)
    curve.push_back({{"episode", pt.episode},
                     {"mean_return", pt.mean_return},
                     {"mean_steps", pt.mean_steps},
                     {"epsilon", pt.epsilon}});
  return nlohmann::json{{"episodes", r.params.episodes},
                        {"success_rate", r.success_rate},
                        {"mean_steps", r.mean_steps},
                        {"optimal_mean_steps", r.optimal_mean_steps},
                        {"optimal_fraction", r.optimal_fraction},
                        {"mean_return", r.mean_return},
                        {"eval_episodes", r.params.eval_episodes},
                        {"eval_success_rate", r.eval_success_rate},
                        {"eval_mean_steps", r.eval_mean_steps},
                        {"train_steps", r.train_steps},
                        {"train_seconds", r.train_seconds},
                        {"train_steps_per_second", r.train_steps_per_second},
                        {"learning_curve", std::move(curve)},
                        {"hyperparameters", to_json(r.params)}};
}

}  // namespace qprio::taxi
