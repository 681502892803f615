// The flaky-by-revision rule on both backends (one statement, server/store/flaky_evidence.h): a test that
// passed in one cycle and failed in another of the same revision is flaky evidence naming the newest
// earlier cycle that disagrees, whether the commit knew the tests' ids or resolved them; skips and a failure
// against an error are no disagreement; other revisions, cycles without one, and cycles beyond the newest
// 20 earlier ones of the revision are not compared.
#include <gtest/gtest.h>

#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "server/store/store.h"
#include "tests/support/store_fixture.h"

namespace qprio::store {
namespace {

using qprio::testing::numbered;
using qprio::testing::StoreContract;

class StoreRevisionDisagreements : public StoreContract {};
INSTANTIATE_STORE_CONTRACT(StoreRevisionDisagreements);

// A cycle with these verdicts (no rerun marked flaky) of `revision` (none when empty).
NewCycle cycle_of(const std::string& id, const std::string& revision,
                  const std::vector<std::pair<std::string, tcp::Verdict>>& verdicts) {
  NewCycle c;
  c.project = "alpha";
  c.client_id = id;
  c.content_hash = "hash-" + id;
  if (!revision.empty()) c.revision = revision;
  for (const auto& [test, verdict] : verdicts) {
    ResultRecord r;
    r.test = test;
    r.verdict = verdict;
    c.results.push_back(r);
    if (tcp::is_failure(verdict)) ++c.failures;
    TestHistoryRecord h;
    h.test = test;
    h.history = Blob(4, 1);
    h.last_verdict = verdict;
    c.histories.push_back(std::move(h));
  }
  c.tests = static_cast<std::uint32_t>(c.results.size());
  return c;
}

// test -> the (cycle, other cycle) pairs of its revision evidence, oldest first.
std::map<std::string, std::vector<std::pair<std::string, std::string>>> revision_evidence(const Store& store) {
  std::map<std::string, std::vector<std::pair<std::string, std::string>>> out;
  const auto rows = store.flaky_tests("alpha", 1000);
  EXPECT_TRUE(rows.has_value());
  for (const auto& row : rows.value_or(std::vector<FlakyTestRow>{})) {
    for (const auto& e : row.evidence) {
      if (e.other_cycle) out[row.test].emplace_back(e.cycle, *e.other_cycle);
    }
  }
  return out;
}

using enum tcp::Verdict;

TEST_P(StoreRevisionDisagreements, APassAgainstAFailureOfTheSameRevisionIsEvidenceSkipsAndErrorsAreNot) {
  const auto opened = open();
  Store& store = *opened;
  store.commit_cycle(cycle_of("c1", "A", {{"flips", failed}, {"back", passed}, {"skips", failed}, {"errs", failed}}));
  store.commit_cycle(cycle_of("c2", "A", {{"flips", passed}, {"back", error}, {"skips", skipped}, {"errs", error}}));
  const auto evidence = revision_evidence(store);
  ASSERT_EQ(evidence.size(), 2u);
  EXPECT_EQ(evidence.at("flips"), (std::vector<std::pair<std::string, std::string>>{{"c2", "c1"}}));
  EXPECT_EQ(evidence.at("back"), (std::vector<std::pair<std::string, std::string>>{{"c2", "c1"}}));
  const auto rows = store.flaky_tests("alpha", 1000);
  ASSERT_TRUE(rows.has_value());
  ASSERT_EQ(rows->size(), 2u);
  EXPECT_EQ((*rows)[0].test, "back");
  EXPECT_EQ((*rows)[0].evidence[0].revision, std::optional<std::string>("A"));
}

TEST_P(StoreRevisionDisagreements, TheEvidenceNamesTheNewestEarlierCycleThatDisagrees) {
  const auto opened = open();
  Store& store = *opened;
  store.commit_cycle(cycle_of("c1", "A", {{"t", failed}}));
  store.commit_cycle(cycle_of("c2", "A", {{"t", passed}}));
  store.commit_cycle(cycle_of("c3", "A", {{"t", passed}}));  // agrees with c2: the newest that disagrees is c1
  store.commit_cycle(cycle_of("c4", "A", {{"t", failed}}));  // disagrees with c3 and c2: c3
  EXPECT_EQ(revision_evidence(store).at("t"),
            (std::vector<std::pair<std::string, std::string>>{{"c2", "c1"}, {"c3", "c1"}, {"c4", "c3"}}));
}

TEST_P(StoreRevisionDisagreements, ARerunWhoseTestIdsAreNotCachedFindsTheSameEvidence) {
  {
    const auto first = open();
    first->commit_cycle(cycle_of("c1", "A", {{"t", failed}, {"u", passed}}));
  }
  const auto second = open();  // a restarted daemon, or another replica: no test id cached
  second->commit_cycle(cycle_of("c2", "A", {{"t", passed}, {"u", passed}, {"new", failed}}));
  const auto evidence = revision_evidence(*second);
  ASSERT_EQ(evidence.size(), 1u);
  EXPECT_EQ(evidence.at("t"), (std::vector<std::pair<std::string, std::string>>{{"c2", "c1"}}));
}

TEST_P(StoreRevisionDisagreements, OtherRevisionsAndCyclesWithoutOneAreNotCompared) {
  const auto opened = open();
  Store& store = *opened;
  store.commit_cycle(cycle_of("c1", "B", {{"t", failed}}));
  store.commit_cycle(cycle_of("c2", "C", {{"t", passed}}));
  store.commit_cycle(cycle_of("c3", "", {{"t", failed}}));
  store.commit_cycle(cycle_of("c4", "", {{"t", passed}}));
  EXPECT_TRUE(revision_evidence(store).empty());
}

TEST_P(StoreRevisionDisagreements, OnlyTheNewestTwentyEarlierCyclesOfTheRevisionAreCompared) {
  const auto opened = open();
  Store& store = *opened;
  store.commit_cycle(cycle_of("c1", "A", {{"t", failed}}));
  for (std::uint64_t k = 2; k <= 22; ++k) store.commit_cycle(cycle_of(numbered("c", k), "A", {{"t", passed}}));
  const auto evidence = revision_evidence(store).at("t");
  ASSERT_EQ(evidence.size(), 20u);  // c2 ... c21 against c1; c22's newest 20 earlier cycles are c2 ... c21
  EXPECT_EQ(evidence.front(), (std::pair<std::string, std::string>{"c2", "c1"}));
  EXPECT_EQ(evidence.back(), (std::pair<std::string, std::string>{"c21", "c1"}));
}

}  // namespace
}  // namespace qprio::store
