// Prioritizer: everything qprio knows about one project (per-test history features and the
// pairwise Q-agent's model), the one code path shared by `qprio replay` and the daemon.
// A copyable value (the daemon learns on a copy and swaps it in after the commit): each test has a dense
// id, its history sits at that index of pages shared copy-on-write (HistoryPages), and the table of names
// is shared between copies until a copy learns a new name, so a copy of 100,000 tests copies no string and
// no history until it writes one. Not thread-safe: callers
// serialise writers; const methods may run concurrently with each other (also on copies sharing names).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/tcp/agent_config.h"
#include "core/tcp/change_evidence.h"
#include "core/tcp/change_set.h"
#include "core/tcp/change_signals.h"
#include "core/tcp/test_history.h"
#include "core/tcp/history_pages.h"
#include "core/tcp/prior_orders.h"
#include "core/tcp/agent_model.h"
#include "core/tcp/rank_objective.h"
#include "core/tcp/result.h"
#include "core/util/interned_names.h"

namespace qprio::tcp {

struct LearnReport {
  std::size_t ranked_tests = 0;   // non-skipped tests of the cycle
  std::size_t failures = 0;       // real failures (a flaky failure trains as a pass)
  std::size_t pairs_trained = 0;
};

class Prioritizer {
 public:
  explicit Prioritizer(AgentConfig config = {});

  // The order in which to run `tests`: a permutation of 0..tests.size()-1 (indices into `tests`).
  // Uses only what earlier cycles taught; tests never seen get the cold-start policy.
  // Tests that will not run (trails_others) come after all the others, in the agent's order among them.
  // Deterministic for a given state; duplicates in `tests` are ranked like any other entry.
  std::vector<std::size_t> rank(std::span<const std::string> tests) const;
  // The same order from the tests' histories as histories_of(tests) returned them (callers that read the
  // histories themselves look each name up once).
  std::vector<std::size_t> rank(std::span<const std::string> tests, std::span<const TestHistory* const> found) const;
  // The same for names held elsewhere (a cycle's results).
  std::vector<std::size_t> rank(std::span<const std::string_view> tests, std::span<const TestHistory* const> found) const;
  // The same, reading the cycle's change: what it says of each test (change_signals.h) enters the agent's
  // pair state. An empty change gives exactly the order of the overloads above.
  // `objective`: what the order is for (rank_objective.h). A subset cut from the front of it
  // (first_failure) can follow another history rule than a whole order; every other overload ranks a
  // whole order.
  std::vector<std::size_t> rank(std::span<const std::string> tests, std::span<const TestHistory* const> found,
                                const ChangeSet& changes, RankObjective objective = RankObjective::all_failures) const;
  std::vector<std::size_t> rank(std::span<const std::string_view> tests, std::span<const TestHistory* const> found,
                                const ChangeSet& changes, RankObjective objective = RankObjective::all_failures) const;
  // The same with what the change says of each test already read (signals[i] for tests[i], from
  // cycle_change_signals or change_signals_of): a caller that ranks and then learns the same cycle reads
  // the change once. Empty `signals`: the order without a change.
  std::vector<std::size_t> rank(std::span<const std::string_view> tests, std::span<const TestHistory* const> found,
                                std::span<const ChangeSignal> signals) const;
  // rank(tests, found, signals), and whether that order differs from rank(tests, found), the order without
  // the change: an evaluation's change_moved_order, mostly decided by the one ranking
  // (agent_ranking.h, rank_by_agent_with_change). Empty `signals`: the order without, not moved.
  struct ChangeMovedOrder {
    std::vector<std::size_t> order;
    bool moved = false;
  };
  // `orders`, when given, keeps the prior orders this ranking sorted (prior_orders.h), for a learn() of the
  // same cycle with the same signals (the names of `tests` must outlive it).
  ChangeMovedOrder rank_and_compare(std::span<const std::string_view> tests, std::span<const TestHistory* const> found,
                                    std::span<const ChangeSignal> signals, PriorOrders* orders = nullptr) const;
  // What the change says of each test (its file from its history), as the ranking reads it: the
  // dashboard's reasons.
  std::vector<ChangeSignal> change_signals_of(std::span<const std::string_view> tests,
                                              std::span<const TestHistory* const> found, const ChangeSet& changes) const;
  // Whether a test with this history ranks after every other test: one recorded only as skipped (it will
  // not run), or an id that only ever errored (a collection error) and is absent from the newest cycle.
  bool trails_others(const TestHistory* h) const noexcept;
  // history(t) for each test, in order (nullptr for a test never seen).
  std::vector<const TestHistory*> histories_of(std::span<const std::string> tests) const;
  std::vector<const TestHistory*> histories_of(std::span<const std::string_view> tests) const;

  // A test's id: 0, 1, ... in the order tests were first learned, the same in every copy of this
  // prioritizer and in what they learn later; kUnknownTest for a name never learned. Callers that meet a
  // cycle's names several times look each up once and pass the ids on.
  using TestId = std::uint32_t;
  static constexpr TestId kUnknownTest = util::InternedNames::kAbsent;
  TestId id_of(std::string_view test) const noexcept { return names_->find(test); }
  // The history of an id (nullptr for kUnknownTest).
  const TestHistory* history_at(TestId id) const noexcept {
    return id == kUnknownTest ? nullptr : &histories_[id];  // ids come from names_: id < histories_.size()
  }

  // Learns from one finished, merged cycle: trains the agent on its verdicts (against the
  // features as they were before this cycle), then folds the cycle into the history features.
  LearnReport learn(std::span<const MergedResult> cycle);
  // The same with ids[k] == id_of(cycle[k].test), as this prioritizer or the one it was copied from
  // answered (a name learned since may still be kUnknownTest).
  LearnReport learn(std::span<const MergedResult> cycle, std::span<const TestId> ids);
  // The same for a cycle that ran on `changes`: training reads what the change said of each test (from
  // the evidence before this cycle), then the evidence learns which tests failed with it.
  LearnReport learn(std::span<const MergedResult> cycle, const ChangeSet& changes);
  LearnReport learn(std::span<const MergedResult> cycle, std::span<const TestId> ids, const ChangeSet& changes);
  // The same with the cycle's signals already read: signals[k] for cycle[k] as cycle_change_signals
  // gives them (empty when `changes` is).
  // `orders`: what rank_and_compare of this cycle's ranked tests kept, read where it holds the views
  // training reads (the same tests, model and signals), else ignored.
  LearnReport learn(std::span<const MergedResult> cycle, std::span<const TestId> ids, const ChangeSet& changes,
                    std::span<const ChangeSignal> signals, PriorOrders* orders = nullptr);
  // What the change says of each of the cycle's tests as learn() reads it, before learning: its
  // result's file, else its history's, against the evidence of earlier cycles, the name weights taken
  // over the cycle's ranked (non-skipped) tests. One per entry of `cycle`; a skipped entry's is zero.
  // Empty when `changes` is.
  std::vector<ChangeSignal> cycle_change_signals(std::span<const MergedResult> cycle, std::span<const TestId> ids,
                                                 const ChangeSet& changes) const;

  // Expected duration (seconds) of a test from its history; the cold-start estimate when unknown.
  double expected_duration(std::string_view test) const;
  // The same from the test's history (nullptr: never seen).
  double expected_duration(const TestHistory* history) const noexcept;
  // Median expected duration of the known tests (0 before any): the scale of Smith's-rule eps.
  double median_expected_duration() const noexcept;
  const TestHistory* history(std::string_view test) const;
  // Calls f(name, history) for every test with a history (skipped-only tests included), in id order
  // (callers that show them sort them themselves).
  template <typename F>
  void for_each_history(F&& f) const {
    for (std::size_t id = 0; id < histories_.size(); ++id)
      f(names_->name(static_cast<TestId>(id)), histories_[id]);
  }
  // Tests with a history (skipped-only tests included); known_tests() counts those that ran.
  std::size_t histories() const noexcept { return histories_.size(); }
  std::size_t known_tests() const noexcept;
  std::uint64_t cycles_seen() const noexcept;

  // Approximate heap bytes held (histories with their names and features, the agent's tables): what a cache
  // of prioritizers budgets with. O(known tests); counts capacities, not allocator overhead beyond one
  // node header per history.
  std::size_t memory_bytes() const noexcept;

  const AgentModel& model() const noexcept;
  // The project's change evidence (change_evidence.h): learned from the cycles that carried changes.
  const ChangeEvidence& change_evidence() const noexcept { return *evidence_; }
  const AgentConfig& config() const noexcept;

  // Rebuilds a prioritizer from persisted parts (the daemon's store).
  static Prioritizer restore(AgentModel model, std::vector<std::pair<std::string, TestHistory>> histories,
                             std::uint64_t cycles_seen, ChangeEvidence evidence = {});

 private:
  template <class Name>
  std::vector<std::size_t> rank_names(std::span<const Name> tests, std::span<const TestHistory* const> found,
                                      const ChangeSet& changes, RankObjective objective) const;
  template <class Name>
  std::vector<TestView> views_of(std::span<const Name> tests, std::span<const TestHistory* const> found,
                                 std::span<const ChangeSignal> signals) const;
  // Tests that will not run moved after the others (trails_others), the order among each kept; whether
  // any was moved.
  bool trailing_last(std::vector<std::size_t>& order, std::span<const TestHistory* const> found) const;
  template <class Name>
  std::vector<std::size_t> rank_with_signals(std::span<const Name> tests, std::span<const TestHistory* const> found,
                                             std::span<const ChangeSignal> signals,
                                             RankObjective objective = RankObjective::all_failures) const;
  template <class Name>
  std::vector<ChangeSignal> signals_of(std::span<const Name> tests, std::span<const TestHistory* const> found,
                                       const ChangeSet& changes) const;
  template <class Name>
  std::vector<const TestHistory*> histories_of_names(std::span<const Name> tests) const;
  double cold_duration() const noexcept;
  void recount();  // the running totals below, from the histories (after restore)
  void update_median();

  AgentModel model_;
  // The names by id: shared with the copies made since, cloned by a writer before it adds one to a
  // shared table (readers of the other copies never see it change).
  std::shared_ptr<util::InternedNames> names_ = std::make_shared<util::InternedNames>();
  // What the change signals read of each name, by id (the first ids; the rest are worked out when read),
  // kept for every name once the project has read a change; shared between copies, cloned by a writer.
  std::shared_ptr<NameFacts> name_facts_ = std::make_shared<NameFacts>();
  void extend_name_facts();
  HistoryPages histories_;  // by id, one per name
  // Shared with the copies made since, cloned by a writer that learns a change (as names_ is).
  std::shared_ptr<ChangeEvidence> evidence_ = std::make_shared<ChangeEvidence>();
  std::uint64_t cycles_seen_ = 0;
  // Running totals over known tests, kept in step with histories_ so cold-start estimates stay O(1).
  std::size_t known_count_ = 0;
  double duration_sum_ = 0.0;  // of median_recent_duration()
  double median_duration_ = 0.0;  // refreshed once per learn()
};

}  // namespace qprio::tcp
