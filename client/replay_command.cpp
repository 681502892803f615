// `qprio replay`: the prequential replay of a recorded CI history through the Prioritizer, with baselines.
#include <unistd.h>

#include <charconv>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "client/command.h"
#include "core/replay/dataset.h"
#include "core/replay/replay.h"
#include "core/replay/replay_json.h"
#include "core/replay/subset_json.h"
#include "core/replay/subset_replay.h"

namespace qprio::client {

namespace {

// Seeds travel through JSON, whose numbers are exact only up to 2^53.
constexpr std::uint64_t kMaxSeed = (std::uint64_t{1} << 53) - 1;

struct ReplayFlags {
  std::string input;
  std::string format = "auto";
  std::string seed = "1";
  bool json = false;
  bool ignore_changes = false;
  std::string per_cycle;
  std::string subset;      // --subset: a share of each cycle's expected test time ("20%" or "0.2")
  std::string confidence;  // --confidence: the share of failing cycles to catch ("90%" or "0.9")
  std::string full_every;  // --full-every: every Nth cycle runs everything (0 = never)
};

// Redraws one stderr line at most ~100 times per run so a long replay is not slowed by the terminal.
class ProgressBar {
 public:
  explicit ProgressBar(bool enabled) : enabled_(enabled) {}
  ~ProgressBar() { clear(); }
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  void update(std::size_t done, std::size_t total) {
    if (!enabled_ || total == 0) return;
    const std::size_t permille = done * 1000 / total;
    if (drawn_ && permille / 10 == last_ / 10 && done != total) return;
    last_ = permille;
    drawn_ = true;
    constexpr std::size_t width = 30;
    const std::size_t filled = done * width / total;
    std::string bar(filled, '=');
    bar.resize(width, ' ');
    std::fprintf(stderr, "\rqprio replay: [%s] %zu/%zu cycles", bar.c_str(), done, total);
    std::fflush(stderr);
  }

  void clear() {
    if (!drawn_) return;
    std::fputs("\r\033[K", stderr);
    std::fflush(stderr);
    drawn_ = false;
  }

 private:
  bool enabled_;
  bool drawn_ = false;
  std::size_t last_ = 0;
};

std::string metric_cell(const std::optional<double>& v) {
  if (!v) return "     -";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%6.4f", *v);
  return buf;
}

void print_table(const std::string& input, replay::Format format, std::uint64_t seed,
                 const replay::ReplaySummary& s, double seconds) {
  std::printf("qprio replay of %s (format %s, seed %llu)\n", input.c_str(), std::string(to_string(format)).c_str(),
              static_cast<unsigned long long>(seed));
  std::printf("  %zu cycles (%zu with failures), %zu distinct tests, %zu rows, %zu after merging retries\n",
              s.cycles, s.cycles_with_failures, s.tests, s.rows, s.merged_rows);
  if (s.cycles_with_changes > 0) std::printf("  %zu cycles carry changed files\n", s.cycles_with_changes);
  // APFDc (time to failure, what a CI user waits for) is the headline; NRPA stays for the tp_rl paper.
  std::printf("\n  %-20s %8s %8s %8s %8s\n", "ranker", "APFDc", "APFD", "NRPA", "NRPA6");
  for (replay::Ranker r : replay::kRankers) {
    const tcp::MetricMeans& m = s.of(r);
    std::printf("  %-20s %8s %8s %8s %8s\n", std::string(to_string(r)).c_str(), metric_cell(m.apfdc()).c_str(),
                metric_cell(m.apfd()).c_str(), metric_cell(m.nrpa()).c_str(), metric_cell(m.nrpa6()).c_str());
  }
  std::printf("\n  APFDc/APFD: mean over cycles with failures; NRPA: over all cycles; NRPA6: cycles with >= 6 tests\n");
  std::printf("  time: %.3f s in all; train ms/cycle median %.3f, p99 %.3f; rank ms/cycle median %.3f, p99 %.3f\n",
              seconds, s.train_ms_per_cycle.median, s.train_ms_per_cycle.p99, s.rank_ms_per_cycle.median,
              s.rank_ms_per_cycle.p99);
}

std::string share_cell(const std::optional<double>& v) {
  if (!v) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4f", *v);
  return buf;
}

void print_subset_table(const replay::SubsetSummary& s) {
  const replay::SubsetOptions& o = s.options;
  const bool confidence = o.mode == replay::SubsetMode::confidence;
  std::printf("\n  subset: %s %.4g%% %s", confidence ? "confidence" : "share", o.value * 100,
              confidence ? "of the failing cycles caught (share chosen before each cycle)" : "of expected test time");
  if (o.full_every > 0) std::printf(", every %zu. cycle runs everything", o.full_every);
  std::printf("\n  %-20s %8s %8s %8s %8s %8s %8s %7s", "ranker", "caught", "missed", "found", "never", "to-find",
              "saved", "full");
  if (confidence) std::printf(" %8s %8s", "share", "min-win");
  std::printf("\n");
  for (replay::Ranker r : replay::kSubsetRankers) {
    const replay::SubsetRankerSummary& k = s.of(r);
    std::printf("  %-20s %8s %8zu %8zu %8zu %8s %8s %7zu", std::string(to_string(r)).c_str(),
                share_cell(k.caught()).c_str(), k.missed_failures, k.found_later, k.never_found,
                share_cell(k.cycles_to_find()).c_str(), share_cell(k.time_saved()).c_str(), k.full_runs);
    if (confidence)
      std::printf(" %8s %8s", share_cell(k.confidence_share()).c_str(), share_cell(k.min_full_window()).c_str());
    std::printf("\n");
  }
  std::printf("  caught: failing cycles with a selected failing test; missed: failing tests not selected, found:\n"
              "  of them selected and failing later (to-find: mean cycles until then), never: not found; saved: share\n"
              "  of actual test time not run");
  if (confidence)
    std::printf(";\n  share: mean share chosen; min-win: lowest caught share over %zu failing cycles",
                replay::kSubsetWindowCycles);
  std::printf("\n");
}

// "20%" (0 < x <= 100) or a fraction "0.2" (0 < x <= 1).
double parse_share(const char* flag, const std::string& text) {
  const bool percent = !text.empty() && text.back() == '%';
  const std::string number = percent ? text.substr(0, text.size() - 1) : text;
  double value = 0.0;
  const char* end = number.data() + number.size();
  const auto [ptr, ec] = std::from_chars(number.data(), end, value);
  const double limit = percent ? 100.0 : 1.0;
  if (number.empty() || ec != std::errc{} || ptr != end || !(value > 0.0 && value <= limit)) {
    std::string message = flag;
    message += " must be a share in (0%, 100%], as 20% or 0.2, got '";
    message += text;
    message += "'";
    throw UsageError(message);
  }
  return percent ? value / 100.0 : value;
}

std::optional<replay::SubsetOptions> parse_subset(const ReplayFlags& flags) {
  if (!flags.subset.empty() && !flags.confidence.empty())
    throw UsageError("--subset and --confidence exclude each other: give one");
  if (flags.subset.empty() && flags.confidence.empty()) {
    if (!flags.full_every.empty()) throw UsageError("--full-every needs --subset or --confidence");
    return std::nullopt;
  }
  replay::SubsetOptions o;
  o.mode = flags.subset.empty() ? replay::SubsetMode::confidence : replay::SubsetMode::share;
  o.value = flags.subset.empty() ? parse_share("--confidence", flags.confidence) : parse_share("--subset", flags.subset);
  if (!flags.full_every.empty()) {
    const char* end = flags.full_every.data() + flags.full_every.size();
    const auto [ptr, ec] = std::from_chars(flags.full_every.data(), end, o.full_every);
    if (ec != std::errc{} || ptr != end || o.full_every > 100000)
      throw UsageError("--full-every must be an integer in 0..100000 (0 = never), got '" + flags.full_every + "'");
  }
  return o;
}

std::uint64_t parse_seed(const std::string& text) {
  std::uint64_t value = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc{} || ptr != end || value > kMaxSeed)
    throw UsageError("--seed must be an integer in 0..2^53-1, got '" + text + "'");
  return value;
}

int run_replay(const ReplayFlags& flags) {
  const auto started = std::chrono::steady_clock::now();
  const std::uint64_t seed = parse_seed(flags.seed);
  const std::optional<replay::Format> format = replay::parse_format(flags.format);
  if (!format) throw UsageError("--format must be auto, tp_rl, retecs, csv or jsonl");
  const std::optional<replay::SubsetOptions> subset = parse_subset(flags);

  replay::Dataset dataset;
  try {
    dataset = replay::read_dataset(flags.input, *format);
  } catch (const replay::DatasetError& e) {
    // One message, status 2, nothing on stdout: a malformed history yields no partial summary.
    throw UsageError(flags.input + ": " + e.what());
  }

  std::ofstream per_cycle;
  if (!flags.per_cycle.empty()) {
    per_cycle.open(flags.per_cycle, std::ios::out | std::ios::trunc);
    if (!per_cycle) throw UsageError("--per-cycle: cannot write " + flags.per_cycle);
  }

  replay::ReplayOptions options;
  options.seed = seed;
  options.read_changes = !flags.ignore_changes;
  ProgressBar progress(isatty(STDERR_FILENO) == 1);
  const replay::ReplaySummary summary =
      replay::replay(dataset, options, [&](const replay::CycleRecord& record, std::size_t total) {
        if (per_cycle.is_open()) per_cycle << replay::cycle_to_json(record).dump() << '\n';
        progress.update(record.index + 1, total);
      });
  progress.clear();
  std::optional<replay::SubsetSummary> subsets;
  if (subset) {
    // Its own pass: each ranker learns only what its subsets ran, so the full replay's models are no use.
    subsets = replay::replay_subsets(dataset, options, *subset);
  }
  if (per_cycle.is_open()) {
    per_cycle.close();
    if (!per_cycle) throw std::runtime_error("--per-cycle: writing " + flags.per_cycle + " failed");
  }

  // `seconds` covers reading the file too: it is what a user waits for.
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  if (flags.json) {
    nlohmann::json out = replay::summary_to_json(summary);
    out["seconds"] = seconds;
    out["format"] = std::string(to_string(dataset.format));
    out["seed"] = seed;
    if (subsets) replay::add_subset_json(out, *subsets, replay::kSubsetRankers);
    std::cout << out.dump() << "\n";
  } else {
    print_table(flags.input, dataset.format, seed, summary, seconds);
    if (subsets) print_subset_table(*subsets);
  }
  std::cout.flush();
  return 0;
}

}  // namespace

Command add_replay_command(CLI::App& parent) {
  auto flags = std::make_shared<ReplayFlags>();
  Command command;
  command.app = parent.add_subcommand(
      "replay", "Replay a recorded CI history prequentially and score the agent against baselines");
  command.app->add_option("--input", flags->input, "CI history file (tp_rl, RETECS, qprio CSV or JSON Lines of cycles; gzipped or plain)")
      ->required()
      ->type_name("FILE");
  command.app->add_option("--format", flags->format, "input format: auto, tp_rl, retecs, csv or jsonl (default auto)")
      ->check(CLI::IsMember({"auto", "tp_rl", "retecs", "csv", "jsonl"}))
      ->type_name("FORMAT");
  command.app->add_option("--seed", flags->seed, "seed of the agent and the random baseline, 0..2^53-1 (default 1)")
      ->type_name("K");
  command.app->add_flag("--json", flags->json, "print exactly one JSON summary object instead of the table");
  command.app->add_flag("--ignore-changes", flags->ignore_changes,
                        "rank every cycle as if it carried no changed files (the history-only figures)");
  command.app->add_option("--per-cycle", flags->per_cycle, "also write one JSON line per cycle to this file")
      ->type_name("OUT.jsonl");
  command.app->add_option("--subset", flags->subset,
                          "also simulate running only this share of each cycle's expected test time (20% or 0.2): "
                          "each ranker learns only what its subsets ran")
      ->type_name("SHARE");
  command.app->add_option("--confidence", flags->confidence,
                          "also simulate subsets sized before each cycle to catch this share of failing cycles "
                          "(90% or 0.9), from the last 50 failing cycles seen (everything runs until 10)")
      ->type_name("SHARE");
  command.app->add_option("--full-every", flags->full_every,
                          "with --subset or --confidence: every Nth cycle runs everything (0 = never, the default)")
      ->type_name("N");
  command.run = [flags] { return run_replay(*flags); };
  return command;
}

}  // namespace qprio::client
