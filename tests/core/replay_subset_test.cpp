// The subset replay on small synthetic histories: caught, missed, cycles to find and time saved computed by
// hand; the full-run cadence; each ranker learning only what its subsets ran (durations included); a
// confidence target running everything until it has seen kMinConfidenceCycles failing cycles and reading
// only cycles that ran everything (a subset cycle's share never enters its window); and the time
// saved equal to the arithmetic of the selections the observer reports.
#include "core/replay/subset_replay.h"

#include <gtest/gtest.h>

#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/replay/subset_json.h"
#include "tests/support/paths.h"

namespace qprio::replay {
namespace {

constexpr double kEps = 1e-12;
constexpr std::array<Ranker, 1> kLatestFailure = {Ranker::latest_failure};

// One csv row per test: "cycle,test,verdict,duration".
std::string rows(const std::string& cycle, const std::vector<std::pair<std::string, std::string>>& verdicts,
                 const std::map<std::string, double>& durations = {}) {
  std::string out;
  for (const auto& [test, verdict] : verdicts) {
    const auto d = durations.find(test);
    out += cycle;
    out += ',';
    out += test;
    out += ',';
    out += verdict;
    out += ',';
    out += std::to_string(d == durations.end() ? 1.0 : d->second);
    out += '\n';
  }
  return out;
}

std::vector<std::pair<std::string, std::string>> cycle_of(const std::string& failing) {
  std::vector<std::pair<std::string, std::string>> v;
  for (const char* t : {"a", "b", "c", "d"})
    v.emplace_back(t, failing.find(t) != std::string::npos ? "failed" : "passed");
  return v;
}

// Six cycles of a, b, c, d (1 s each, but d took 9 s in c2 while it was not selected). A 25% subset runs one
// test (1 of 4 expected seconds); the first cycle runs everything (nothing known: every test expected 0 s),
// and c5 is a full run (--full-every 5).
Dataset six_cycles() {
  std::string text = "cycle,test,verdict,duration\n";
  text += rows("c1", cycle_of(""));
  text += rows("c2", cycle_of("c"), {{"d", 9.0}});
  text += rows("c3", cycle_of("ac"));
  text += rows("c4", cycle_of("c"));
  text += rows("c5", cycle_of("c"));
  text += rows("c6", cycle_of("bd"));
  return parse_dataset(text, Format::csv);
}

SubsetOptions quarter_every_five() {
  SubsetOptions o;
  o.mode = SubsetMode::share;
  o.value = 0.25;
  o.full_every = 5;
  return o;
}

// A SubsetCycle with its own copies (the observer's spans end with the call).
struct Seen {
  std::size_t index = 0;
  Ranker ranker = Ranker::agent;
  std::vector<std::string> tests;
  std::vector<std::size_t> order;
  std::vector<bool> selected;
  std::vector<double> expected;
  bool full_run = false;
  std::optional<double> target_share;
};

std::vector<Seen> observed(const Dataset& d, const SubsetOptions& o, std::span<const Ranker> rankers,
                           SubsetSummary* summary = nullptr) {
  std::vector<Seen> cycles;
  const SubsetSummary s = replay_subsets(d, ReplayOptions{}, o, rankers, [&](const SubsetCycle& c) {
    cycles.push_back(Seen{c.index, c.ranker, {c.tests.begin(), c.tests.end()}, {c.order.begin(), c.order.end()},
                          c.selected, {c.expected.begin(), c.expected.end()}, c.full_run, c.target_share});
  });
  if (summary) *summary = s;
  return cycles;
}

std::string first_of(const Seen& c) { return c.tests[c.order[0]]; }

TEST(SubsetReplay, HandComputedCaughtMissedCyclesToFindAndTimeSaved) {
  SubsetSummary s;
  const auto cycles = observed(six_cycles(), quarter_every_five(), kLatestFailure, &s);
  ASSERT_EQ(cycles.size(), 6u);
  const SubsetRankerSummary& k = s.of(Ranker::latest_failure);
  // Failing: c2..c6. Caught: c3 (a ran and failed) and c5 (the full run). Missed: c in c2, c3, c4 (found
  // in c5: 3 + 2 + 1 cycles later), b and d in c6 (never found).
  EXPECT_EQ(k.failing_cycles, 5u);
  EXPECT_EQ(k.caught_cycles, 2u);
  EXPECT_NEAR(*k.caught(), 0.4, kEps);
  EXPECT_EQ(k.missed_failures, 5u);
  EXPECT_EQ(k.found_later, 3u);
  EXPECT_EQ(k.never_found, 2u);
  EXPECT_NEAR(*k.cycles_to_find(), 2.0, kEps);
  EXPECT_EQ(k.full_runs, 1u);
  // 6 x 4 s + 8 s more of d in c2; not run: 3 tests in c2 (11 s), c3, c4, c6 (3 s each).
  EXPECT_NEAR(k.actual_seconds, 32.0, kEps);
  EXPECT_NEAR(*k.time_saved(), 20.0 / 32.0, kEps);
  EXPECT_EQ(k.selected_tests, 4u + 1 + 1 + 1 + 4 + 1);
  ASSERT_EQ(k.windows.size(), 1u);
  EXPECT_EQ(k.windows[0].failing_cycles, 5u);
  EXPECT_EQ(k.windows[0].caught, 2u);

  const nlohmann::json j = subset_ranker_to_json(k);
  EXPECT_EQ(j.at("subset_caught"), 0.4);
  EXPECT_EQ(j.at("subset_missed_failures"), 5);
  EXPECT_EQ(j.at("subset_cycles_to_find"), 2.0);
  EXPECT_EQ(j.at("subset_never_found"), 2);
  EXPECT_EQ(j.at("subset_full_runs"), 1);
}

TEST(SubsetReplay, LearnsOnlyWhatRan) {
  const auto cycles = observed(six_cycles(), quarter_every_five(), kLatestFailure);
  // c's failures in c2 and c3 were not run, so never learned: c3 and c4 still lead with the test that did.
  EXPECT_EQ(first_of(cycles[2]), "a");  // nothing failed that ran: by name
  EXPECT_EQ(first_of(cycles[3]), "a");  // a failed in c3, where it ran
  EXPECT_EQ(first_of(cycles[5]), "c");  // c's failure in the full run c5 was learned
  // d took 9 s in c2 where it did not run: its expected duration in c3 is still the 1 s it took in c1.
  for (std::size_t i = 0; i < cycles[2].tests.size(); ++i) EXPECT_NEAR(cycles[2].expected[i], 1.0, kEps);
  // The first cycle knows nothing: every test is expected 0 s, so every test fits.
  for (bool selected : cycles[0].selected) EXPECT_TRUE(selected);
  EXPECT_EQ(cycles[1].selected, (std::vector<bool>{true, false, false, false}));
}

TEST(SubsetReplay, FullEveryCadence) {
  EXPECT_FALSE(is_full_run(0, 0));
  EXPECT_FALSE(is_full_run(9, 0));
  EXPECT_TRUE(is_full_run(0, 1));
  std::vector<std::size_t> full;
  for (std::size_t i = 0; i < 12; ++i)
    if (is_full_run(i, 5)) full.push_back(i);
  EXPECT_EQ(full, (std::vector<std::size_t>{4, 9}));

  std::string text = "cycle,test,verdict,duration\n";
  for (int c = 1; c <= 12; ++c) text += rows(std::string("k") += std::to_string(c), cycle_of("d"));
  SubsetSummary s;
  const auto cycles = observed(parse_dataset(text, Format::csv), quarter_every_five(), kLatestFailure, &s);
  for (const Seen& c : cycles) {
    EXPECT_EQ(c.full_run, c.index == 4 || c.index == 9) << c.index;
    if (!c.full_run) continue;
    EXPECT_FALSE(c.target_share.has_value());
    for (bool selected : c.selected) EXPECT_TRUE(selected);
  }
  EXPECT_EQ(s.of(Ranker::latest_failure).full_runs, 2u);
}

TEST(SubsetReplay, ConfidenceWithFewerThanTenFailingCyclesRunsEverything) {
  std::string text = "cycle,test,verdict,duration\n";
  for (int c = 1; c <= 12; ++c) text += rows(std::string("k") += std::to_string(c), cycle_of("c"));
  SubsetOptions o;
  o.mode = SubsetMode::confidence;
  o.value = 0.9;
  SubsetSummary s;
  const auto cycles = observed(parse_dataset(text, Format::csv), o, kLatestFailure, &s);
  ASSERT_EQ(cycles.size(), 12u);
  for (std::size_t c = 0; c < tcp::kMinConfidenceCycles; ++c) {
    EXPECT_FALSE(cycles[c].target_share.has_value()) << c;
    for (bool selected : cycles[c].selected) EXPECT_TRUE(selected) << c;
  }
  // From the 11th cycle on, ten failing cycles were seen: c failed first in each of them after the first
  // (it leads and is no longer than any other), so every budget catches it: share 0, one test runs.
  ASSERT_TRUE(cycles[10].target_share.has_value());
  EXPECT_NEAR(*cycles[10].target_share, 0.0, kEps);
  EXPECT_EQ(first_of(cycles[10]), "c");
  EXPECT_EQ(cycles[10].selected, (std::vector<bool>{false, false, true, false}));
  const SubsetRankerSummary& k = s.of(Ranker::latest_failure);
  EXPECT_EQ(k.everything_runs, tcp::kMinConfidenceCycles);
  EXPECT_EQ(k.confidence_share_cycles, 2u);
  EXPECT_EQ(k.caught_cycles, 12u);
  EXPECT_NEAR(*k.time_saved(), 6.0 / 48.0, kEps);
}

TEST(SubsetReplay, ConfidenceShareComesFromTheFirstFailureOfEarlierCycles) {
  // b fails every cycle; a (never failing, 1 s) stays ahead of it by name, so b's first failure is at 2 of
  // 4 expected seconds: after ten failing cycles the 90% share is 0.5 and the fill runs a and b.
  std::string text = "cycle,test,verdict,duration\n";
  for (int c = 1; c <= 12; ++c) text += rows(std::string("k") += std::to_string(c), cycle_of("b"));
  SubsetOptions o;
  o.mode = SubsetMode::confidence;
  o.value = 0.9;
  const auto cycles = observed(parse_dataset(text, Format::csv), o, std::array<Ranker, 1>{Ranker::shortest_first});
  ASSERT_TRUE(cycles[11].target_share.has_value());
  EXPECT_NEAR(*cycles[11].target_share, 0.5, kEps);
  EXPECT_EQ(cycles[11].selected, (std::vector<bool>{true, true, false, false}));
}

// Ten failing cycles where b fails (first failure at 2 of 4 expected seconds under shortest_first), then
// cycles where a fails (share 0: it leads and is no longer than any other).
Dataset b_then_a(int a_cycles) {
  std::string text = "cycle,test,verdict,duration\n";
  for (int c = 1; c <= 10 + a_cycles; ++c) text += rows(std::string("k") += std::to_string(c), cycle_of(c <= 10 ? "b" : "a"));
  return parse_dataset(text, Format::csv);
}

TEST(SubsetReplay, SubsetCycleShareDoesNotEnterTheConfidenceWindow) {
  // Only the ten warm-up cycles ran everything, so the window stays theirs: had the subset cycles' shares
  // (0, caught by a subset that ran a and b) entered a window of ten, the target would be 0 from k21 on.
  SubsetOptions o;
  o.mode = SubsetMode::confidence;
  o.value = 0.9;
  o.confidence_cycles = 10;
  SubsetSummary s;
  const auto cycles = observed(b_then_a(15), o, std::array<Ranker, 1>{Ranker::shortest_first}, &s);
  ASSERT_EQ(cycles.size(), 25u);
  for (std::size_t c = 10; c < cycles.size(); ++c) {
    ASSERT_TRUE(cycles[c].target_share.has_value()) << c;
    EXPECT_NEAR(*cycles[c].target_share, 0.5, kEps) << c;
    EXPECT_EQ(cycles[c].selected, (std::vector<bool>{true, true, false, false})) << c;
  }
  EXPECT_EQ(s.of(Ranker::shortest_first).caught_cycles, 25u);
}

TEST(SubsetReplay, FullRunShareEntersTheConfidenceWindow) {
  // The same history with a full run every 2nd cycle: the ten full runs k12, k14, ..., k30 fill the window
  // of ten with a's share 0, so k31 runs only a; the subset cycles between them still leave it alone.
  SubsetOptions o;
  o.mode = SubsetMode::confidence;
  o.value = 0.9;
  o.confidence_cycles = 10;
  o.full_every = 2;
  const auto cycles = observed(b_then_a(21), o, std::array<Ranker, 1>{Ranker::shortest_first});
  ASSERT_EQ(cycles.size(), 31u);
  ASSERT_TRUE(cycles[10].target_share.has_value());
  EXPECT_NEAR(*cycles[10].target_share, 0.5, kEps);
  for (std::size_t c = 11; c < 30; c += 2) EXPECT_TRUE(cycles[c].full_run) << c;
  ASSERT_TRUE(cycles[30].target_share.has_value());
  EXPECT_NEAR(*cycles[30].target_share, 0.0, kEps);
  EXPECT_EQ(cycles[30].selected, (std::vector<bool>{true, false, false, false}));
}

TEST(SubsetReplay, InvalidOptionsThrowNamingTheField) {
  SubsetOptions o;
  for (double bad : {0.0, -0.1, 1.5}) {
    o.value = bad;
    EXPECT_THROW(o.validate(), std::invalid_argument) << bad;
  }
  o.value = 1.0;
  EXPECT_NO_THROW(o.validate());
  o.confidence_cycles = 9;
  try {
    o.validate();
    ADD_FAILURE() << "confidence_cycles 9 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("confidence_cycles"), std::string::npos) << e.what();
  }
  o.confidence_cycles = 50;
  o.full_every = 100001;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

// Over a real fixture and every ranker: subset_time_saved is exactly the actual seconds of the tests the
// observer reports unselected over all actual seconds.
TEST(SubsetReplay, TimeSavedIsTheArithmeticOfTheSelections) {
  const Dataset d = read_dataset(testing::fixtures_dir() / "replay" / "retecs_additional.csv", Format::automatic);
  std::vector<std::map<std::string, double>> seconds(d.cycles.size());  // merged durations per cycle
  for (std::size_t c = 0; c < d.cycles.size(); ++c)
    for (const tcp::MergedResult& m : tcp::merge_retries(d.cycles[c].results)) seconds[c][m.test] = m.duration;
  SubsetOptions o;
  o.value = 0.3;
  o.full_every = 3;
  std::array<double, kRankerCount> skipped{}, total{};
  const SubsetSummary s = replay_subsets(d, ReplayOptions{}, o, kSubsetRankers, [&](const SubsetCycle& c) {
    for (std::size_t i = 0; i < c.tests.size(); ++i) {
      const double sec = seconds[c.index].at(c.tests[i]);
      total[static_cast<std::size_t>(c.ranker)] += sec;
      if (!c.selected[i]) skipped[static_cast<std::size_t>(c.ranker)] += sec;
    }
  });
  for (Ranker r : kSubsetRankers) {
    const auto k = static_cast<std::size_t>(r);
    ASSERT_GT(total[k], 0.0) << to_string(r);
    EXPECT_NEAR(*s.of(r).time_saved(), skipped[k] / total[k], 1e-9) << to_string(r);
    EXPECT_EQ(s.of(r).failing_cycles, s.of(Ranker::optimal).failing_cycles) << to_string(r);
  }
}

}  // namespace
}  // namespace qprio::replay
