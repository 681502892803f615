// Subset replay: the feedback loop of a team that runs only a subset of each cycle (`qprio replay --subset
// 20%` / `--confidence 90%`, optionally `--full-every N`). Each ranker gets its own Prioritizer that learns
// only the tests its subsets ran, so an unselected test's history freezes exactly as it would on a daemon
// that never receives its result; the summary counts what each ranker's subsets caught, missed, found later
// and saved. Each call owns its Prioritizers and shares nothing: concurrent calls are safe; the observer runs
// on the caller's thread.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/replay/dataset.h"
#include "core/replay/replay.h"
#include "core/tcp/subset.h"

namespace qprio::replay {

enum class SubsetMode : std::uint8_t {
  share,       // every cycle runs `value` of its expected test time (tcp::fill_time_budget)
  confidence,  // the share is chosen before each cycle from the earlier failing cycles (share_for_confidence)
};

struct SubsetOptions {
  SubsetMode mode = SubsetMode::share;
  double value = 0.2;              // the share, or the confidence target; in (0, 1]
  std::size_t full_every = 0;      // the Nth, 2Nth, ... cycle (1-based) runs everything; 0 = never
  std::size_t confidence_cycles = tcp::kDefaultConfidenceCycles;  // failing cycles the target reads
  // Throws std::invalid_argument naming the field out of range.
  void validate() const;
};

// Whether the cycle at 0-based `index` is a full run under `full_every` (the daemon's cadence: every Nth cycle).
bool is_full_run(std::size_t index, std::size_t full_every) noexcept;

// The prequential check, over consecutive windows of this many (ground-truth) failing cycles.
inline constexpr std::size_t kSubsetWindowCycles = 50;

struct SubsetWindow {
  std::size_t failing_cycles = 0;
  std::size_t caught = 0;
};

struct SubsetRankerSummary {
  std::size_t failing_cycles = 0;   // cycles with a failing ranked test (ground truth, every test)
  std::size_t caught_cycles = 0;    // of them, a selected test failed
  std::size_t missed_failures = 0;  // failing tests not selected, over all cycles
  std::size_t found_later = 0;      // of them, the test was selected and failed in a later cycle
  std::size_t never_found = 0;      // the others
  double cycles_to_find_sum = 0.0;  // summed cycles until each found_later failure was found
  std::size_t full_runs = 0;        // cycles run in full because of --full-every
  std::size_t everything_runs = 0;  // confidence: cycles run in full for want of kMinConfidenceCycles
  std::size_t forced_first = 0;     // cycles where nothing fitted and the first test was taken
  std::size_t ranked_tests = 0;     // summed over cycles
  std::size_t selected_tests = 0;
  double actual_seconds = 0.0;      // the cycles' actual test time, summed
  double unselected_seconds = 0.0;  // of it, the tests not selected
  double expected_seconds = 0.0;           // the cycles' expected test time, as each cycle's ranker knew it
  double selected_expected_seconds = 0.0;  // of it, the selected tests'
  double confidence_share_sum = 0.0;    // the shares the confidence target chose
  std::size_t confidence_share_cycles = 0;  // cycles whose share came from the target
  std::vector<SubsetWindow> windows;  // per kSubsetWindowCycles failing cycles, the last one possibly partial

  std::optional<double> caught() const;             // caught_cycles / failing_cycles
  std::optional<double> cycles_to_find() const;     // mean over found_later
  std::optional<double> time_saved() const;         // unselected_seconds / actual_seconds
  std::optional<double> expected_share() const;     // selected_expected_seconds / expected_seconds
  std::optional<double> confidence_share() const;   // mean chosen share
  std::optional<double> min_full_window() const;    // lowest caught share of a full window
};

// The rankers the subset loop simulates: every ranker of the replay (each needs its own histories).
inline constexpr std::array<Ranker, kRankerCount> kSubsetRankers = kRankers;

struct SubsetSummary {
  SubsetOptions options;
  std::array<SubsetRankerSummary, kRankerCount> rankers;  // indexed by Ranker
  const SubsetRankerSummary& of(Ranker r) const { return rankers[static_cast<std::size_t>(r)]; }
};

// What one ranker's subset was in one cycle (for tests and per-cycle output).
struct SubsetCycle {
  std::size_t index = 0;
  Ranker ranker = Ranker::agent;
  std::span<const std::string> tests;          // the ranked tests, as the cycle lists them
  std::span<const std::size_t> order;          // the ranker's order (indices into tests)
  std::vector<bool> selected;                  // by index into tests
  std::span<const double> expected;            // expected seconds by index into tests, as the ranker knew them
  bool full_run = false;
  std::optional<double> target_share;  // the share asked for (none when everything ran on purpose)
};
using SubsetObserver = std::function<void(const SubsetCycle&)>;

// Runs the whole history once per ranker in `rankers`. Throws tcp::ConfigError for an invalid agent
// configuration and std::invalid_argument for invalid subset options.
SubsetSummary replay_subsets(const Dataset& dataset, const ReplayOptions& options, const SubsetOptions& subset,
                             std::span<const Ranker> rankers = kSubsetRankers, const SubsetObserver& observer = {});

}  // namespace qprio::replay
