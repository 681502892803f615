// The committed test ids a store remembers between commits (TestIdCache) and the last-seen cycle that
// moved from each tests row to the history row (SQLite schema 7, PostgreSQL schema 2): a remembered id
// is never one of a transaction that rolled back, nor of a deleted project, nor of a database another
// connection rewrote; and which cycle last saw a test reads the same whether its result came with a
// history, without one, or the history without a result.
#include <gtest/gtest.h>

#include <string>
#include <string_view>
#include <vector>

#include "server/store/sqlite/sqlite_store.h"
#include "server/store/store.h"
#include "server/store/test_id_cache.h"
#include "tests/support/store_fixture.h"

namespace qprio::store {
namespace {

using qprio::testing::make_cycle;
using qprio::testing::StoreContract;
using qprio::testing::TempDir;

// ---- TestIdCache alone -------------------------------------------------------------------------

std::vector<std::int64_t> find_all(TestIdCache& cache, const CachedProject& p, const std::vector<std::string_view>& names) {
  std::vector<std::int64_t> ids(names.size());
  cache.find(p, names, ids);
  return ids;
}

TEST(TestIdCache, RemembersIdsPerProjectAndFindsThemByName) {
  TestIdCache cache(1 << 20);
  const CachedProject a{1, 100}, b{2, 100};
  const std::vector<std::string_view> names = {"t1", "t2", "t3"};
  const std::vector<std::int64_t> ids = {11, 12, 13};
  EXPECT_EQ(find_all(cache, a, names), (std::vector<std::int64_t>{0, 0, 0}));
  cache.remember(a, names, ids);
  EXPECT_EQ(find_all(cache, a, names), ids);
  EXPECT_EQ(find_all(cache, b, names), (std::vector<std::int64_t>{0, 0, 0}));
  EXPECT_EQ(find_all(cache, a, {"t4", "t2", ""}), (std::vector<std::int64_t>{0, 12, 0}));
}

TEST(TestIdCache, ManyNamesSurviveGrowth) {
  TestIdCache cache(64 << 20);
  const CachedProject p{7, 1};
  std::vector<std::string> owned;
  for (int i = 0; i < 5000; ++i) owned.push_back("suite/test_" + std::to_string(i));
  std::vector<std::string_view> names(owned.begin(), owned.end());
  std::vector<std::int64_t> ids;
  for (int i = 0; i < 5000; ++i) ids.push_back(1000 + i);
  // In two batches, the second repeating part of the first: kept ids are not replaced.
  cache.remember(p, std::span(names).first(3000), std::span(ids).first(3000));
  std::vector<std::int64_t> other(ids);
  for (auto& id : other) id += 1;
  cache.remember(p, std::span(names).subspan(2000), std::span(other).subspan(2000));
  const auto found = find_all(cache, p, names);
  for (int i = 0; i < 5000; ++i) EXPECT_EQ(found[i], i < 3000 ? 1000 + i : 1001 + i) << i;
}

TEST(TestIdCache, AProjectCreatedAgainUnderTheSameIdIsAnotherEntry) {
  TestIdCache cache(1 << 20);
  cache.remember({1, 100}, std::vector<std::string_view>{"t"}, std::vector<std::int64_t>{5});
  EXPECT_EQ(find_all(cache, {1, 200}, {"t"}), (std::vector<std::int64_t>{0}));
  cache.remember({1, 200}, std::vector<std::string_view>{"u"}, std::vector<std::int64_t>{6});
  EXPECT_EQ(find_all(cache, {1, 100}, {"t"}), (std::vector<std::int64_t>{0}));  // the stale entry is gone
  EXPECT_EQ(find_all(cache, {1, 200}, {"u", "t"}), (std::vector<std::int64_t>{6, 0}));
}

TEST(TestIdCache, ForgetAndClearDropEntries) {
  TestIdCache cache(1 << 20);
  cache.remember({1, 1}, std::vector<std::string_view>{"t"}, std::vector<std::int64_t>{5});
  cache.remember({2, 1}, std::vector<std::string_view>{"t"}, std::vector<std::int64_t>{6});
  cache.forget(1);
  EXPECT_EQ(find_all(cache, {1, 1}, {"t"}), (std::vector<std::int64_t>{0}));
  EXPECT_EQ(find_all(cache, {2, 1}, {"t"}), (std::vector<std::int64_t>{6}));
  cache.clear();
  EXPECT_EQ(find_all(cache, {2, 1}, {"t"}), (std::vector<std::int64_t>{0}));
  EXPECT_EQ(cache.bytes(), 0u);
}

TEST(TestIdCache, BeyondItsBoundTheLeastRecentlyUsedProjectGoes) {
  std::vector<std::string> owned;
  for (int i = 0; i < 1000; ++i) owned.push_back("a_test_name_of_some_length_" + std::to_string(i));
  const std::vector<std::string_view> names(owned.begin(), owned.end());
  std::vector<std::int64_t> ids(names.size());
  for (std::size_t i = 0; i < ids.size(); ++i) ids[i] = static_cast<std::int64_t>(i) + 1;
  TestIdCache probe(1 << 30);
  probe.remember({1, 1}, names, ids);
  const std::size_t one = probe.bytes();

  TestIdCache cache(one * 2 + one / 2);  // room for two projects of this size
  cache.remember({1, 1}, names, ids);
  cache.remember({2, 1}, names, ids);
  EXPECT_EQ(find_all(cache, {1, 1}, {names[0]})[0], 1);  // project 1 used last
  cache.remember({3, 1}, names, ids);                    // evicts project 2
  EXPECT_EQ(find_all(cache, {2, 1}, {names[0]})[0], 0);
  EXPECT_EQ(find_all(cache, {1, 1}, {names[0]})[0], 1);
  EXPECT_EQ(find_all(cache, {3, 1}, {names[0]})[0], 1);
  EXPECT_LE(cache.bytes(), one * 2 + one / 2);
}

TEST(TestIdCache, AProjectLargerThanTheBoundIsNotCachedAndEvictsNothing) {
  TestIdCache cache(4096);
  cache.remember({1, 1}, std::vector<std::string_view>{"small"}, std::vector<std::int64_t>{1});
  std::vector<std::string> owned;
  for (int i = 0; i < 1000; ++i) {
    std::string name = "t";  // not "t" + ...: GCC 12 warns falsely (-Wrestrict) on that form
    name += std::to_string(i);
    owned.push_back(name);
  }
  const std::vector<std::string_view> names(owned.begin(), owned.end());
  const std::vector<std::int64_t> ids(names.size(), 9);
  cache.remember({2, 1}, names, ids);
  EXPECT_EQ(find_all(cache, {2, 1}, {names[0]})[0], 0);
  EXPECT_EQ(find_all(cache, {1, 1}, {"small"})[0], 1);
}

TEST(TestIdCache, ZeroBytesCachesNothing) {
  TestIdCache cache(0);
  cache.remember({1, 1}, std::vector<std::string_view>{"t"}, std::vector<std::int64_t>{5});
  EXPECT_EQ(find_all(cache, {1, 1}, {"t"})[0], 0);
}

// ---- Both backends -------------------------------------------------------------------------------

class StoreTestIds : public StoreContract {};
INSTANTIATE_STORE_CONTRACT(StoreTestIds);

// The results of a committed cycle, by test name (cycle_results orders them by name).
std::vector<std::string> result_names(Store& store, const std::string& project, const std::string& cycle) {
  std::vector<std::string> names;
  const auto read = store.cycle_results(project, cycle);
  if (!read) return names;
  for (const auto& r : read->results) names.push_back(r.test);
  return names;
}

NewCycle cycle_of(const std::string& project, const std::string& id, const std::vector<std::string>& tests,
                  std::uint64_t version) {
  NewCycle c = make_cycle(project, id, tests.size(), version, 0);
  for (std::size_t i = 0; i < tests.size(); ++i) {
    c.results[i].test = tests[i];
    c.histories[i].test = tests[i];
  }
  return c;
}

TEST_P(StoreTestIds, IdsOfARolledBackCommitAreNotRemembered) {
  auto store = open();
  ASSERT_TRUE(store->commit_cycle(cycle_of("p", "c1", {"a", "b"}, 1)).committed);
  // "c" is created inside a commit that then fails: its id must not be reused for "c" later.
  auto failing = cycle_of("p", "c2", {"a", "b", "c"}, 2);
  failing.histories.back().expected_duration = -1.0;
  EXPECT_THROW(store->commit_cycle(failing), StoreError);
  // "d" may now get the id "c" had in the rolled-back transaction (SQLite reuses rowids).
  ASSERT_TRUE(store->commit_cycle(cycle_of("p", "c2", {"a", "b", "d"}, 2)).committed);
  ASSERT_TRUE(store->commit_cycle(cycle_of("p", "c3", {"a", "b", "c", "d"}, 3)).committed);
  EXPECT_EQ(result_names(*store, "p", "c3"), (std::vector<std::string>{"a", "b", "c", "d"}));
  const auto state = store->load_project_state("p");
  ASSERT_TRUE(state);
  ASSERT_EQ(state->histories.size(), 4u);
  EXPECT_EQ(state->histories[2].test, "c");
  EXPECT_EQ(state->histories[2].history, cycle_of("p", "c3", {"a", "b", "c", "d"}, 3).histories[2].history);
}

TEST_P(StoreTestIds, ADeletedProjectCreatedAgainGetsItsOwnIds) {
  auto store = open();
  ASSERT_TRUE(store->commit_cycle(cycle_of("p", "c1", {"a", "b", "c"}, 1)).committed);
  ASSERT_TRUE(store->commit_cycle(cycle_of("p", "c2", {"a", "b", "c"}, 2)).committed);
  ASSERT_TRUE(store->delete_project("p"));
  // Created again, its tests in another order: each id is the new project's.
  ASSERT_TRUE(store->commit_cycle(cycle_of("p", "c1", {"c", "x", "a"}, 1)).committed);
  ASSERT_TRUE(store->commit_cycle(cycle_of("p", "c2", {"a", "b", "c", "x"}, 2)).committed);
  EXPECT_EQ(result_names(*store, "p", "c1"), (std::vector<std::string>{"a", "c", "x"}));
  EXPECT_EQ(result_names(*store, "p", "c2"), (std::vector<std::string>{"a", "b", "c", "x"}));
  const auto counts = store->list_projects();
  ASSERT_EQ(counts.size(), 1u);
  EXPECT_EQ(counts[0].tests, 4u);
}

TEST_P(StoreTestIds, AnotherStoreOnTheSameDatabaseDeletingAndCreatingTheProjectIsSeen) {
  // Two stores on one database: two replicas on PostgreSQL, two processes on one SQLite file.
  auto first = open();
  ASSERT_TRUE(first->commit_cycle(cycle_of("p", "c1", {"a", "b"}, 1)).committed);
  ASSERT_TRUE(first->commit_cycle(cycle_of("p", "c2", {"a", "b"}, 2)).committed);  // ids now cached
  {
    auto second = open();
    ASSERT_TRUE(second->delete_project("p"));
    ASSERT_TRUE(second->commit_cycle(cycle_of("p", "c1", {"z", "b", "a"}, 1)).committed);
  }
  ASSERT_TRUE(first->commit_cycle(cycle_of("p", "c2", {"a", "b", "z"}, 2)).committed);
  EXPECT_EQ(result_names(*first, "p", "c2"), (std::vector<std::string>{"a", "b", "z"}));
  const auto state = first->load_project_state("p");
  ASSERT_TRUE(state);
  ASSERT_EQ(state->histories.size(), 3u);
  for (const auto& h : state->histories) EXPECT_EQ(h.runs, 2u) << h.test;  // each history its own row
}

TEST_P(StoreTestIds, NewTestsJoinCachedOnesInOneCommit) {
  auto store = open();
  ASSERT_TRUE(store->commit_cycle(cycle_of("p", "c1", {"a", "b"}, 1)).committed);
  ASSERT_TRUE(store->commit_cycle(cycle_of("p", "c2", {"a", "new1", "b", "new2"}, 2)).committed);
  ASSERT_TRUE(store->commit_cycle(cycle_of("p", "c3", {"new2", "a", "new1", "b"}, 3)).committed);
  EXPECT_EQ(result_names(*store, "p", "c2"), (std::vector<std::string>{"a", "b", "new1", "new2"}));
  EXPECT_EQ(result_names(*store, "p", "c3"), (std::vector<std::string>{"a", "b", "new1", "new2"}));
  const auto state = store->load_project_state("p");
  ASSERT_TRUE(state);
  ASSERT_EQ(state->histories.size(), 4u);
  for (const auto& h : state->histories) EXPECT_EQ(h.runs, 3u) << h.test;
}

TEST_P(StoreTestIds, HistoriesInAnotherOrderThanTheResultsLandOnTheirTests) {
  auto store = open();
  ASSERT_TRUE(store->commit_cycle(cycle_of("p", "c1", {"a", "b", "c"}, 1)).committed);
  auto shuffled = cycle_of("p", "c2", {"a", "b", "c"}, 2);
  std::swap(shuffled.histories[0], shuffled.histories[2]);
  shuffled.histories[0].expected_duration = 7.0;  // now c's
  ASSERT_TRUE(store->commit_cycle(shuffled).committed);
  const auto state = store->load_project_state("p");
  ASSERT_TRUE(state);
  ASSERT_EQ(state->histories.size(), 3u);
  EXPECT_EQ(state->histories[2].test, "c");
  EXPECT_DOUBLE_EQ(state->histories[2].expected_duration, 7.0);
}

// The test row's last-seen cycle as the per-test view reads it.
std::uint64_t last_seen(Store& store, const std::string& project, const std::string& test) {
  const auto row = store.test_results(project, test, 10);
  return row ? row->test.last_seen_seq : 0;
}

TEST_P(StoreTestIds, LastSeenIsTheNewestCycleWithAResultWhereverItIsWritten) {
  auto store = open();
  ASSERT_TRUE(store->commit_cycle(cycle_of("p", "c1", {"a", "b", "c"}, 1)).committed);
  // Cycle 2: "a" with a result and a history, "b" with a result but no history, "c" with a history
  // but no result, "d" new with a history only (created, never seen).
  auto second = cycle_of("p", "c2", {"a", "b"}, 2);
  second.histories.pop_back();
  for (const char* name : {"c", "d"}) {
    TestHistoryRecord h = second.histories.front();
    h.test = name;
    second.histories.push_back(h);
  }
  ASSERT_TRUE(store->commit_cycle(second).committed);
  EXPECT_EQ(last_seen(*store, "p", "a"), 2u);
  EXPECT_EQ(last_seen(*store, "p", "b"), 2u);
  EXPECT_EQ(last_seen(*store, "p", "c"), 1u);
  EXPECT_EQ(last_seen(*store, "p", "d"), 0u);
  const auto a = store->test_results("p", "a", 10);
  ASSERT_TRUE(a && a->test.last_seen_cycle);
  EXPECT_EQ(*a->test.last_seen_cycle, "c2");
  // Cycle 3 sees only "c" and "d"; the two newest cycles are 2 and 3.
  ASSERT_TRUE(store->commit_cycle(cycle_of("p", "c3", {"c", "d"}, 3)).committed);
  EXPECT_EQ(last_seen(*store, "p", "c"), 3u);
  EXPECT_EQ(last_seen(*store, "p", "d"), 3u);
  EXPECT_EQ(store->recent_tests("p", 1), (std::vector<std::string>{"c", "d"}));
  EXPECT_EQ(store->recent_tests("p", 2), (std::vector<std::string>{"a", "b", "c", "d"}));
}

TEST_P(StoreTestIds, RepairKeepsTheLastSeenCycles) {
  auto store = open();
  ASSERT_TRUE(store->commit_cycle(cycle_of("p", "c1", {"a", "b"}, 1)).committed);
  ASSERT_TRUE(store->commit_cycle(cycle_of("p", "c2", {"a"}, 2)).committed);
  auto state = store->load_project_state("p");
  ASSERT_TRUE(state && state->model);
  ModelRecord model = state->model.value();
  model.version = 3;
  for (auto& h : state->histories) h.last_seen_seq = 1;  // what a repair that knew less would write
  ASSERT_TRUE(store->replace_model_and_histories("p", 2, model, state->histories));
  EXPECT_EQ(last_seen(*store, "p", "a"), 2u);
  EXPECT_EQ(last_seen(*store, "p", "b"), 1u);
  EXPECT_EQ(store->recent_tests("p", 1), (std::vector<std::string>{"a"}));
  // And commits after the repair go on from there.
  ASSERT_TRUE(store->commit_cycle(cycle_of("p", "c3", {"b"}, 4)).committed);
  EXPECT_EQ(last_seen(*store, "p", "b"), 3u);
  EXPECT_EQ(last_seen(*store, "p", "a"), 2u);
}

// ---- SQLite only ---------------------------------------------------------------------------------

TEST(StoreTestIdsSqlite, AnotherConnectionWritingTheFileClearsTheCache) {
  TempDir dir;
  SqliteStore first(dir.file("q.db"));
  ASSERT_TRUE(first.commit_cycle(cycle_of("p", "c1", {"a", "b"}, 1)).committed);
  ASSERT_TRUE(first.commit_cycle(cycle_of("p", "c2", {"a", "b"}, 2)).committed);
  {
    // Same project row id (SQLite reuses the largest rowid), and its tests' ids swapped by order.
    SqliteStore second(dir.file("q.db"));
    ASSERT_TRUE(second.delete_project("p"));
    ASSERT_TRUE(second.commit_cycle(cycle_of("p", "c1", {"b", "a"}, 1)).committed);
  }
  auto next = cycle_of("p", "c2", {"a", "b"}, 2);
  next.histories[0].expected_duration = 3.0;  // a's
  ASSERT_TRUE(first.commit_cycle(next).committed);
  const auto state = first.load_project_state("p");
  ASSERT_TRUE(state);
  ASSERT_EQ(state->histories.size(), 2u);
  EXPECT_EQ(state->histories[0].test, "a");
  EXPECT_DOUBLE_EQ(state->histories[0].expected_duration, 3.0);
  EXPECT_EQ(result_names(first, "p", "c2"), (std::vector<std::string>{"a", "b"}));
}

TEST(StoreTestIdsSqlite, WithoutACacheCommitsLookEveryNameUp) {
  TempDir dir;
  StoreOptions options;
  options.test_id_cache_bytes = 0;
  SqliteStore store(dir.file("q.db"), options);
  ASSERT_TRUE(store.commit_cycle(cycle_of("p", "c1", {"a", "b"}, 1)).committed);
  ASSERT_TRUE(store.commit_cycle(cycle_of("p", "c2", {"b", "c", "a"}, 2)).committed);
  EXPECT_EQ(result_names(store, "p", "c2"), (std::vector<std::string>{"a", "b", "c"}));
}

}  // namespace
}  // namespace qprio::store
