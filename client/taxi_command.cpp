// `qprio taxi`: trains and evaluates the Taxi-v3 Q-learning benchmark and prints its report.
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "client/command.h"
#include "core/taxi/taxi_benchmark.h"

namespace qprio::client {

namespace {

// Every hyperparameter flag, in the order of `hyperparameters`; the field name is the flag with
// underscores, so the core parser (shared with the daemon's query string) does the validation.
struct TaxiFlag {
  const char* field;
  const char* type_name;
  const char* help;
};

constexpr TaxiFlag kFlags[] = {
    {"episodes", "N", "training episodes, 1..10000000 (default 10000)"},
    {"alpha", "A", "learning rate, (0, 1] (default 0.9)"},
    {"gamma", "G", "discount, [0, 1] (default 0.95)"},
    {"epsilon", "E", "initial exploration rate, [0, 1] (default 1.0)"},
    {"epsilon_decay", "D", "per-episode multiplicative epsilon decay, (0, 1] (default 0.9995)"},
    {"epsilon_min", "M", "epsilon floor, [0, 1] (default 0.01)"},
    {"max_steps", "S", "step cap per episode, training and evaluation, 1..100000 (default 100)"},
    {"eval_episodes", "N", "random greedy evaluation episodes, 1..1000000 (default 100)"},
    {"seed", "K", "random seed, 0..2^53-1 (default 1)"},
};

std::string flag_name(std::string_view field) {
  std::string out = "--";
  for (char c : field) out += c == '_' ? '-' : c;
  return out;
}

struct TaxiOptions {
  std::vector<std::string> values = std::vector<std::string>(std::size(kFlags));
  std::vector<CLI::Option*> options;
  bool json = false;
};

double percent(double fraction) { return 100.0 * fraction; }

void print_report(const taxi::TaxiReport& r) {
  const taxi::TaxiParams& p = r.params;
  std::printf("Taxi-v3 tabular Q-learning, seed %llu\n", static_cast<unsigned long long>(p.seed));
  std::printf("  training:   %llu episodes, %llu steps in %.3f s (%.1f million steps/s)\n",
              static_cast<unsigned long long>(p.episodes), static_cast<unsigned long long>(r.train_steps),
              r.train_seconds, r.train_steps_per_second / 1e6);
  const auto optimal_starts = static_cast<long>(r.optimal_fraction * 300.0 + 0.5);
  std::printf("  300 starts: success %.1f%%, mean steps %.2f (optimal %.2f), optimal on %ld/300 (%.1f%%), "
              "mean return %.2f\n",
              percent(r.success_rate), r.mean_steps, r.optimal_mean_steps, optimal_starts,
              percent(r.optimal_fraction), r.mean_return);
  std::printf("  evaluation: %llu random episodes, success %.1f%%, mean steps %.2f\n",
              static_cast<unsigned long long>(p.eval_episodes), percent(r.eval_success_rate), r.eval_mean_steps);
  std::printf("  hyperparameters: alpha %g, gamma %g, epsilon %g, epsilon_decay %g, epsilon_min %g, max_steps %llu\n",
              p.alpha, p.gamma, p.epsilon, p.epsilon_decay, p.epsilon_min,
              static_cast<unsigned long long>(p.max_steps));
}

int run_taxi(const TaxiOptions& opts) {
  std::vector<std::pair<std::string, std::string>> pairs;
  for (std::size_t i = 0; i < std::size(kFlags); ++i)
    if (opts.options[i]->count() > 0) pairs.emplace_back(kFlags[i].field, opts.values[i]);
  const taxi::TaxiParamsResult parsed = taxi::parse_taxi_params(pairs);
  // Single values were checked by CLI11; this catches combinations the core refuses.
  if (!parsed.ok()) throw UsageError(parsed.error->message_for(flag_name(parsed.error->field)));

  taxi::TaxiProgressCallback progress;
  const bool show_progress = isatty(STDERR_FILENO) == 1;
  if (show_progress) {
    progress = [](const taxi::TaxiProgress& pr) {
      std::fprintf(stderr, "\rqprio taxi: training %llu/%llu episodes (%.0f%%)",
                   static_cast<unsigned long long>(pr.episodes_done),
                   static_cast<unsigned long long>(pr.episodes_total),
                   100.0 * static_cast<double>(pr.episodes_done) / static_cast<double>(pr.episodes_total));
      std::fflush(stderr);
    };
  }
  const taxi::TaxiReport report = taxi::run_taxi_benchmark(parsed.params, progress);
  if (show_progress) std::fputs("\r\033[K", stderr);

  if (opts.json)
    std::cout << taxi::to_json(report).dump() << "\n";
  else
    print_report(report);
  std::cout.flush();
  return 0;
}

}  // namespace

Command add_taxi_command(CLI::App& parent) {
  auto opts = std::make_shared<TaxiOptions>();
  Command command;
  command.app = parent.add_subcommand(
      "taxi", "Train tabular Q-learning on Taxi-v3 and check the greedy policy against the exact optimum");
  for (std::size_t i = 0; i < std::size(kFlags); ++i) {
    // Each value is validated by CLI11 with the core parser the daemon uses too (same ranges, same
    // messages); what remains for run_taxi is only what involves several flags at once.
    const std::string field = kFlags[i].field;
    const CLI::Validator valid(
        [field](std::string& value) -> std::string {
          const taxi::TaxiParamsResult one = taxi::parse_taxi_params(std::vector<std::pair<std::string, std::string>>{{field, value}});
          if (one.ok()) return {};
          // CLI11 puts "--flag: " in front already.
          std::string message = one.error->message_for(flag_name(one.error->field));
          const std::string prefix = flag_name(field) + " ";
          if (message.rfind(prefix, 0) == 0) message.erase(0, prefix.size());
          return message;
        },
        kFlags[i].type_name);
    opts->options.push_back(command.app->add_option(flag_name(kFlags[i].field), opts->values[i], kFlags[i].help)
                                ->type_name(kFlags[i].type_name)
                                ->check(valid));
  }
  command.app->add_flag("--json", opts->json, "print exactly one JSON object instead of the text report");
  command.run = [opts] { return run_taxi(*opts); };
  return command;
}

}  // namespace qprio::client
