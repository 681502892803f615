// Subsets through a real qpriod on SQLite and PostgreSQL: the server's knapsack fill for time_budget and
// time_share (short tests after a long one bought, never empty, tests recorded only as skipped never
// bought, the selected tests first), confidence targets (too few failing cycles; a small subset when the
// failures always sit in a cheap test; only failing cycles that ran everything are read: not a subset
// cycle's, a full run's and a cycle posted without prioritize, skipped results counting as run), full runs (full_every cadence, full with its reason, the project
// setting, the daemon's --full-every), PUT/GET settings (validation, restart, delete, qpriod copy and
// backup), GET subsets against figures computed by hand from the orders served, and that the order
// stored for a cycle is the order as answered.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "tests/support/api_calls.h"
#include "tests/support/daemon.h"
#include "tests/support/postgres_cluster.h"
#include "tests/support/rate_history.h"
#include "core/tcp/pairwise_agent.h"
#include "core/tcp/prioritizer.h"
#include "tests/support/temp_dir.h"

using nlohmann::json;
using qprio::testing::Daemon;
using qprio::testing::DaemonOptions;
using qprio::testing::PostgresCluster;
using qprio::testing::post;
using qprio::testing::run_qpriod;

namespace {

std::string numbered(const char* prefix, int k) { return std::string(prefix).append(std::to_string(k)); }

json result(const std::string& test, const std::string& verdict, double duration) {
  return {{"test", test}, {"verdict", verdict}, {"duration", duration}};
}

json post_json(httplib::Client& cli, const std::string& path, const json& body, int status = 200) {
  const auto res = post(cli, path, body);
  EXPECT_TRUE(res);
  if (!res) return json();
  EXPECT_EQ(res->status, status) << path << " " << body.dump() << " -> " << res->body;
  return json::parse(res->body);
}

json get_json(httplib::Client& cli, const std::string& path, int status = 200) {
  const auto res = cli.Get(path);
  EXPECT_TRUE(res);
  if (!res) return json();
  EXPECT_EQ(res->status, status) << path << " -> " << res->body;
  return json::parse(res->body);
}

json put_json(httplib::Client& cli, const std::string& path, const std::string& body, int status = 200) {
  const auto res = cli.Put(path, body, "application/json");
  EXPECT_TRUE(res);
  if (!res) return json();
  EXPECT_EQ(res->status, status) << path << " " << body << " -> " << res->body;
  return json::parse(res->body);
}

void expect_refusal(const json& body, const std::string& mention) {
  ASSERT_TRUE(body.contains("error")) << body.dump();
  EXPECT_EQ(body["error"]["code"], "invalid_request") << body.dump();
  EXPECT_NE(body["error"]["message"].get<std::string>().find(mention), std::string::npos) << body.dump();
}

// One cycle: every test of `durations` with its duration, those in `failing` failed, those in `skipped`
// skipped.
json cycle_body(const std::string& id, const std::map<std::string, double>& durations,
                const std::set<std::string>& failing, const std::set<std::string>& skipped = {}) {
  json results = json::array();
  for (const auto& [test, seconds] : durations) {
    const std::string verdict = skipped.contains(test) ? "skipped" : failing.contains(test) ? "failed" : "passed";
    results.push_back(result(test, verdict, skipped.contains(test) ? 0.0 : seconds));
  }
  return {{"cycle", id}, {"results", std::move(results)}};
}

json names_of(const std::map<std::string, double>& durations) {
  json names = json::array();
  for (const auto& [test, seconds] : durations) names.push_back(test);
  return names;
}

std::vector<std::string> strings(const json& array) { return array.get<std::vector<std::string>>(); }

// The knapsack fill a client would expect: walk `order`, take each test whose seconds still fit.
std::vector<std::string> knapsack(const std::vector<std::string>& order, const std::map<std::string, double>& seconds,
                                  double budget) {
  std::vector<std::string> taken;
  double left = budget * (1.0 + 1e-12) + 1e-12;
  for (const auto& t : order) {
    if (seconds.at(t) <= left) {
      taken.push_back(t);
      left -= seconds.at(t);
    }
  }
  return taken;
}

// The order answered must be `selected` (in `plain`'s relative order) then the rest of `plain`.
void expect_selected_first(const json& answer, const std::vector<std::string>& plain,
                           const std::vector<std::string>& selected) {
  ASSERT_TRUE(answer.contains("selected")) << answer.dump();
  ASSERT_EQ(answer["selected"].get<std::size_t>(), selected.size()) << answer.dump();
  std::vector<std::string> want = selected;
  for (const auto& t : plain)
    if (std::find(selected.begin(), selected.end(), t) == selected.end()) want.push_back(t);
  EXPECT_EQ(strings(answer["order"]), want) << answer.dump();
}

const std::string kPrioritize = "/api/v1/projects/p/prioritize";
const std::string kCycles = "/api/v1/projects/p/cycles";

class DaemonSubsets : public qprio::testing::DaemonBackendTest {};
INSTANTIATE_DAEMON_BACKENDS(DaemonSubsets);

// A long test that fails every cycle ranks first; the short ones after it fit a budget it does not.
const std::map<std::string, double> kMixed = {{"long", 50.0}, {"a", 1.0}, {"b", 2.0}, {"c", 1.5}, {"d", 3.0}, {"e", 0.5}};

void record_mixed(httplib::Client& cli, int cycles, const std::set<std::string>& skipped = {}) {
  std::map<std::string, double> durations = kMixed;
  for (const auto& s : skipped) durations[s] = 0.0;
  for (int c = 0; c < cycles; ++c) post_json(cli, kCycles, cycle_body(numbered("c", c), durations, {"long"}, skipped), 201);
}

TEST_P(DaemonSubsets, TimeBudgetSelectsShortTestsAfterALongOneAndPutsThemFirst) {
  Daemon daemon(options());
  auto cli = daemon.client();
  record_mixed(cli, 3);
  const std::vector<std::string> plain = strings(post_json(cli, kPrioritize, {{"tests", names_of(kMixed)}})["order"]);
  ASSERT_EQ(plain.front(), "long");
  const json answer = post_json(cli, kPrioritize, {{"tests", names_of(kMixed)}, {"time_budget", 5.0}});
  const auto want = knapsack(plain, kMixed, 5.0);
  EXPECT_EQ(std::find(want.begin(), want.end(), "long"), want.end());
  EXPECT_GE(want.size(), 2u);  // short tests after the long one were bought
  expect_selected_first(answer, plain, want);
  const json& subset = answer["subset"];
  EXPECT_EQ(subset["time_budget"], 5.0);
  double seconds = 0.0;
  for (const auto& t : want) seconds += kMixed.at(t);
  EXPECT_DOUBLE_EQ(subset["expected_seconds"].get<double>(), seconds);
  EXPECT_DOUBLE_EQ(subset["total_expected_seconds"].get<double>(), 58.0);
  EXPECT_DOUBLE_EQ(subset["share"].get<double>(), seconds / 58.0);
  EXPECT_FALSE(subset.contains("forced_first"));
  EXPECT_FALSE(answer.contains("full_run"));
  // The GET form selects the same way (over the project's recent tests, the same six).
  const json got = get_json(cli, "/api/v1/projects/p/prioritize?time_budget=5");
  expect_selected_first(got, plain, want);
  const auto text = cli.Get("/api/v1/projects/p/prioritize?time_budget=5&format=text");
  ASSERT_TRUE(text);
  std::string lines;
  for (const auto& t : want) lines.append(t).append("\n");
  EXPECT_EQ(text->body, lines);
}

TEST_P(DaemonSubsets, ABudgetTooSmallForAnyTestIsNeverEmpty) {
  Daemon daemon(options());
  auto cli = daemon.client();
  record_mixed(cli, 3);
  const std::vector<std::string> plain = strings(post_json(cli, kPrioritize, {{"tests", names_of(kMixed)}})["order"]);
  const json answer = post_json(cli, kPrioritize, {{"tests", names_of(kMixed)}, {"time_budget", 0}});
  expect_selected_first(answer, plain, {plain.front()});
  EXPECT_EQ(answer["subset"]["forced_first"], true);
}

TEST_P(DaemonSubsets, TestsRecordedOnlyAsSkippedAreNeverBought) {
  Daemon daemon(options());
  auto cli = daemon.client();
  record_mixed(cli, 3, {"skip1", "skip2"});
  json names = names_of(kMixed);
  names.push_back("skip1");
  names.push_back("skip2");
  for (const json& ask : {json{{"time_budget", 0}}, json{{"time_budget", 4.0}}, json{{"time_share", 0.5}},
                          json{{"time_share", 1.0}}}) {
    json body = ask;
    body["tests"] = names;
    const json answer = post_json(cli, kPrioritize, body);
    const auto order = strings(answer["order"]);
    const std::size_t selected = answer["selected"].get<std::size_t>();
    ASSERT_GE(selected, 1u) << answer.dump();
    for (std::size_t k = 0; k < selected; ++k) EXPECT_NE(order[k].rfind("skip", 0), 0u) << ask.dump() << answer.dump();
  }
}

TEST_P(DaemonSubsets, TimeShareBudgetsAShareOfTheRequestsExpectedTime) {
  Daemon daemon(options());
  auto cli = daemon.client();
  record_mixed(cli, 3);
  const std::vector<std::string> plain = strings(post_json(cli, kPrioritize, {{"tests", names_of(kMixed)}})["order"]);
  const json answer = post_json(cli, kPrioritize, {{"tests", names_of(kMixed)}, {"time_share", 0.1}});
  const auto want = knapsack(plain, kMixed, 0.1 * 58.0);
  expect_selected_first(answer, plain, want);
  EXPECT_EQ(answer["subset"]["time_share"], 0.1);
  EXPECT_LE(answer["subset"]["share"].get<double>(), 0.1 + 1e-12);
  const json all = post_json(cli, kPrioritize, {{"tests", names_of(kMixed)}, {"time_share", 1}});
  EXPECT_EQ(all["selected"], kMixed.size());
  EXPECT_DOUBLE_EQ(all["subset"]["share"].get<double>(), 1.0);
}

// 21 tests: twenty of 5 s that pass, one of 0.1 s that fails every cycle.
std::map<std::string, double> cheap_failure_suite() {
  std::map<std::string, double> durations;
  for (int k = 0; k < 20; ++k) durations[numbered("t", k)] = 5.0;
  durations["fails"] = 0.1;
  return durations;
}

TEST_P(DaemonSubsets, ConfidenceWithFewerThanTenFailingCyclesSelectsEverythingAndSaysWhy) {
  Daemon daemon(options());
  auto cli = daemon.client();
  const auto suite = cheap_failure_suite();
  for (int c = 0; c < 7; ++c) post_json(cli, kCycles, cycle_body(numbered("c", c), suite, {"fails"}), 201);
  post_json(cli, kCycles, cycle_body("passing", suite, {}), 201);  // passing cycles do not count
  const json answer = post_json(cli, kPrioritize, {{"tests", names_of(suite)}, {"confidence", 0.9}});
  EXPECT_EQ(answer["selected"], suite.size());
  const json& subset = answer["subset"];
  EXPECT_EQ(subset["confidence"], 0.9);
  EXPECT_EQ(subset["cycles"], 7);
  EXPECT_EQ(subset["reason"], "7 failing cycles evaluated; a confidence target needs 10");
  EXPECT_DOUBLE_EQ(subset["share"].get<double>(), 1.0);
}

TEST_P(DaemonSubsets, ConfidencePicksASmallSubsetWhenFailuresAlwaysSitInACheapTest) {
  Daemon daemon(options());
  auto cli = daemon.client();
  const auto suite = cheap_failure_suite();
  for (int c = 0; c < 12; ++c) post_json(cli, kCycles, cycle_body(numbered("c", c), suite, {"fails"}), 201);
  const json answer = post_json(cli, kPrioritize, {{"tests", names_of(suite)}, {"confidence", 0.9}, {"confidence_cycles", 10}});
  ASSERT_EQ(answer["selected"], 1) << answer.dump();
  EXPECT_EQ(answer["order"][0], "fails");
  const json& subset = answer["subset"];
  EXPECT_EQ(subset["cycles"], 10);
  EXPECT_FALSE(subset.contains("reason"));
  EXPECT_LT(subset["share"].get<double>(), 0.01);
  EXPECT_DOUBLE_EQ(subset["expected_seconds"].get<double>(), 0.1);
  // The GET form reads the same cycles.
  const json got = get_json(cli, "/api/v1/projects/p/prioritize?confidence=0.9");
  EXPECT_EQ(got["selected"], 1);
  EXPECT_EQ(got["subset"]["cycles"], 12);
}

// The results of only `tests` of the suite (what a subset ran).
json ran_only(const std::string& id, const std::map<std::string, double>& suite, const std::vector<std::string>& tests,
              const std::set<std::string>& failing) {
  std::map<std::string, double> ran;
  for (const auto& t : tests) ran[t] = suite.at(t);
  return cycle_body(id, ran, failing);
}

TEST_P(DaemonSubsets, ConfidenceReadsOnlyFailingCyclesThatRanEverything) {
  Daemon daemon(options());
  auto cli = daemon.client();
  const auto suite = cheap_failure_suite();
  // Ten failing cycles posted without prioritize: complete, "fails" found first at a tiny share.
  for (int c = 0; c < 10; ++c) post_json(cli, kCycles, cycle_body(numbered("c", c), suite, {"fails"}), 201);
  const json ask = {{"tests", names_of(suite)}, {"confidence", 0.9}, {"confidence_cycles", 10}};
  // Three cycles that ran the confidence subset (only "fails", which failed): had their shares (1 of the
  // time that ran) been read, a window of ten would need share 1 and select everything.
  for (int c = 0; c < 3; ++c) {
    const std::string id = numbered("s", c);
    json body = ask;
    body["cycle"] = id;
    const json answer = post_json(cli, kPrioritize, body);
    ASSERT_EQ(answer["selected"], 1) << answer.dump();
    EXPECT_EQ(answer["subset"]["cycles"], 10);
    post_json(cli, kCycles, ran_only(id, suite, {"fails"}, {"fails"}), 201);
  }
  const json after_subsets = post_json(cli, kPrioritize, ask);
  EXPECT_EQ(after_subsets["selected"], 1) << after_subsets.dump();
  EXPECT_EQ(after_subsets["subset"]["cycles"], 10);
  EXPECT_EQ(get_json(cli, "/api/v1/projects/p/subsets")["cycles"], 10);
  // Two full runs (everything served and every result posted) where a 5 s test fails: both are read, and
  // the 10th of the ten newest complete shares is now one of theirs (t7, now ranked first: 5 of 100.1 s), so
  // the subset buys a 5 s test where it bought only the 0.1 s one.
  for (int c = 0; c < 2; ++c) {
    const std::string id = numbered("f", c);
    json body = ask;
    body["cycle"] = id;
    body["full"] = true;
    const json answer = post_json(cli, kPrioritize, body);
    ASSERT_EQ(answer["selected"], suite.size()) << answer.dump();
    post_json(cli, kCycles, cycle_body(id, suite, {"t7"}), 201);
  }
  const json after_full = post_json(cli, kPrioritize, ask);
  EXPECT_GE(after_full["subset"]["expected_seconds"].get<double>(), 5.0) << after_full.dump();
  EXPECT_GT(after_full["subset"]["share"].get<double>(), 0.04) << after_full.dump();
  EXPECT_EQ(after_full["subset"]["cycles"], 10);
  EXPECT_EQ(get_json(cli, "/api/v1/projects/p/subsets")["cycles"], 12);
}

TEST_P(DaemonSubsets, ACycleWhoseUnselectedTestsAreReportedSkippedRanEverything) {
  Daemon daemon(options());
  auto cli = daemon.client();
  const auto suite = cheap_failure_suite();
  for (int c = 0; c < 10; ++c) post_json(cli, kCycles, cycle_body(numbered("c", c), suite, {"fails"}), 201);
  const json answer = post_json(cli, kPrioritize, {{"tests", names_of(suite)}, {"cycle", "s0"}, {"confidence", 0.9}});
  ASSERT_EQ(answer["selected"], 1) << answer.dump();
  // Every served test is among the results (the unselected ones as skipped): the cycle counts as complete.
  std::set<std::string> skipped;
  for (const auto& [test, seconds] : suite)
    if (test != "fails") skipped.insert(test);
  post_json(cli, kCycles, cycle_body("s0", suite, {"fails"}, skipped), 201);
  EXPECT_EQ(get_json(cli, "/api/v1/projects/p/subsets")["cycles"], 11);
  // A served cycle that posts fewer results than it was served does not.
  post_json(cli, kPrioritize, {{"tests", names_of(suite)}, {"cycle", "s1"}, {"confidence", 0.9}});
  post_json(cli, kCycles, ran_only("s1", suite, {"fails", "t3"}, {"fails"}), 201);
  EXPECT_EQ(get_json(cli, "/api/v1/projects/p/subsets")["cycles"], 11);
}

TEST_P(DaemonSubsets, FullEveryRunsEveryNthCycleAndSaysWhy) {
  Daemon daemon(options());
  auto cli = daemon.client();
  record_mixed(cli, 2);  // the next cycle is the 3rd
  const json body = {{"tests", names_of(kMixed)}, {"full_every", 3}, {"time_share", 0.1}};
  const json full = post_json(cli, kPrioritize, body);
  EXPECT_EQ(full["full_every"], 3);
  EXPECT_EQ(full["full_run"], true);
  EXPECT_EQ(full["full_run_reason"], "every 3rd cycle runs everything: this is cycle 3");
  EXPECT_EQ(full["selected"], kMixed.size());
  EXPECT_EQ(full["subset"]["reason"], "every 3rd cycle runs everything: this is cycle 3");
  post_json(cli, kCycles, cycle_body("c2", kMixed, {"long"}), 201);
  const json next = post_json(cli, kPrioritize, body);  // cycle 4
  EXPECT_EQ(next["full_every"], 3);
  EXPECT_FALSE(next.contains("full_run"));
  EXPECT_LT(next["selected"].get<std::size_t>(), kMixed.size());
  // Without a subset a full run still says so and selects the whole order.
  const json plain = post_json(cli, kPrioritize, {{"tests", names_of(kMixed)}, {"full_every", 2}});
  EXPECT_EQ(plain["full_run_reason"], "every 2nd cycle runs everything: this is cycle 4");
  EXPECT_EQ(plain["selected"], kMixed.size());
  EXPECT_FALSE(plain.contains("subset"));
  // 0 turns it off; the GET form takes the same parameter.
  const json off = post_json(cli, kPrioritize, {{"tests", names_of(kMixed)}, {"full_every", 0}});
  EXPECT_FALSE(off.contains("full_every"));
  EXPECT_FALSE(off.contains("selected"));
  const json got = get_json(cli, "/api/v1/projects/p/prioritize?full_every=1");
  EXPECT_EQ(got["full_run_reason"], "every cycle runs everything: this is cycle 4");
}

TEST_P(DaemonSubsets, FullRunsEverythingWithTheGivenReason) {
  Daemon daemon(options());
  auto cli = daemon.client();
  record_mixed(cli, 2);
  const json asked = post_json(cli, kPrioritize, {{"tests", names_of(kMixed)}, {"time_budget", 1}, {"full", true},
                                                  {"full_reason", "QPRIO_FULL=1"}});
  EXPECT_EQ(asked["full_run"], true);
  EXPECT_EQ(asked["full_run_reason"], "QPRIO_FULL=1");
  EXPECT_EQ(asked["selected"], kMixed.size());
  const json bare = post_json(cli, kPrioritize, {{"tests", names_of(kMixed)}, {"full", true}});
  EXPECT_EQ(bare["full_run_reason"], "the request asked for a full run");
  const json no = post_json(cli, kPrioritize, {{"tests", names_of(kMixed)}, {"full", false}});
  EXPECT_FALSE(no.contains("full_run"));
  const json got = get_json(cli, "/api/v1/projects/p/prioritize?full=true&full_reason=commit%20says%20%5Bqprio%20full%5D");
  EXPECT_EQ(got["full_run_reason"], "commit says [qprio full]");
}

TEST_P(DaemonSubsets, BothFieldsGivenAndBadValuesAreRefusedNamingTheField) {
  Daemon daemon(options());
  auto cli = daemon.client();
  const json tests = json::array({"a", "b"});
  expect_refusal(post_json(cli, kPrioritize, {{"tests", tests}, {"time_budget", 1}, {"confidence", 0.9}}, 400),
                 "confidence cannot be combined with time_budget");
  expect_refusal(post_json(cli, kPrioritize, {{"tests", tests}, {"time_share", 0.2}, {"confidence", 0.9}}, 400),
                 "confidence cannot be combined with time_share");
  expect_refusal(post_json(cli, kPrioritize, {{"tests", tests}, {"time_share", 1.5}}, 400), "time_share must be a number in (0, 1]");
  expect_refusal(post_json(cli, kPrioritize, {{"tests", tests}, {"confidence", 0}}, 400), "confidence must be a number in (0, 1]");
  expect_refusal(post_json(cli, kPrioritize, {{"tests", tests}, {"confidence", 0.9}, {"confidence_cycles", 9}}, 400),
                 "confidence_cycles must be an integer in 10..1000");
  expect_refusal(post_json(cli, kPrioritize, {{"tests", tests}, {"full_every", -1}}, 400), "full_every must be an integer in 0..100000");
  expect_refusal(post_json(cli, kPrioritize, {{"tests", tests}, {"full", "yes"}}, 400), "full must be a boolean");
  expect_refusal(post_json(cli, kPrioritize, {{"tests", tests}, {"full_reason", ""}}, 400), "full_reason must be 1 to 200 bytes");
  expect_refusal(get_json(cli, "/api/v1/projects/p/prioritize?time_budget=1&time_share=0.5", 400),
                 "time_share cannot be combined with time_budget");
  expect_refusal(get_json(cli, "/api/v1/projects/p/prioritize?confidence=2", 400), "confidence must be a number in (0, 1], got '2'");
  expect_refusal(get_json(cli, "/api/v1/projects/p/prioritize?full=maybe", 400), "full must be true, false, 1 or 0");
  EXPECT_FALSE(cli.Get("/api/v1/projects/p")->status == 200);  // nothing was written
}

// An order a subset is cut from is ranked for its first failure (tcp::RankObjective), through the real
// daemon: on a history where the whole order's rule comparison and the subset's disagree, a budget that
// every test fits in answers the first-failure order and a request without one the whole order, each as a
// Prioritizer that learned the same cycles ranks it.
TEST_P(DaemonSubsets, ASubsetIsCutFromTheOrderRankedForItsFirstFailure) {
  const qprio::testing::RateHistory history = qprio::testing::rate_history();
  qprio::tcp::Prioritizer learned;
  for (const auto& results : history.cycles) learned.learn(qprio::tcp::merge_retries(results));
  ASSERT_NE(qprio::tcp::smith_first(learned.model(), qprio::tcp::RankObjective::all_failures),
            qprio::tcp::smith_first(learned.model(), qprio::tcp::RankObjective::first_failure));
  const auto found = learned.histories_of(history.names);
  const auto order_of = [&](qprio::tcp::RankObjective objective) {
    std::vector<std::string> order;
    for (std::size_t i : learned.rank(history.names, found, qprio::tcp::ChangeSet{}, objective))
      order.push_back(history.names[i]);
    return order;
  };
  const std::vector<std::string> whole = order_of(qprio::tcp::RankObjective::all_failures);
  const std::vector<std::string> first = order_of(qprio::tcp::RankObjective::first_failure);
  ASSERT_NE(whole, first);

  Daemon daemon(options());
  auto cli = daemon.client();
  for (std::size_t c = 0; c < history.cycles.size(); ++c) {
    json results = json::array();
    for (const auto& r : history.cycles[c])
      results.push_back(result(r.test, r.verdict == qprio::tcp::Verdict::failed ? "failed" : "passed", r.duration));
    post_json(cli, kCycles, {{"cycle", numbered("c", static_cast<int>(c))}, {"results", std::move(results)}}, 201);
  }
  const json names = history.names;
  EXPECT_EQ(strings(post_json(cli, kPrioritize, {{"tests", names}})["order"]), whole);
  const json budget = post_json(cli, kPrioritize, {{"tests", names}, {"time_budget", 1e9}});
  EXPECT_EQ(budget["selected"], 8);
  EXPECT_EQ(strings(budget["order"]), first);
  EXPECT_EQ(strings(post_json(cli, kPrioritize, {{"tests", names}, {"time_share", 1.0}})["order"]), whole);
}

TEST_P(DaemonSubsets, TheServedOrderIsTheOrderAsAnswered) {
  Daemon daemon(options());
  auto cli = daemon.client();
  record_mixed(cli, 3);
  // "d" (3 s) fails this time; the answered order puts the budget's short tests before "long".
  const json answer =
      post_json(cli, kPrioritize, {{"tests", names_of(kMixed)}, {"time_budget", 5.0}, {"cycle", "served"}});
  const auto order = strings(answer["order"]);
  ASSERT_NE(order.front(), "long");
  double first_failure = 0.0;
  for (const auto& t : order) {
    first_failure += kMixed.at(t);
    if (t == "d") break;
  }
  const json posted = post_json(cli, kCycles, cycle_body("served", kMixed, {"d"}), 201);
  EXPECT_EQ(posted["evaluation"]["source"], "served");
  EXPECT_DOUBLE_EQ(posted["evaluation"]["first_failure_seconds"].get<double>(), first_failure);
}

TEST_P(DaemonSubsets, SettingsRoundtripSurviveARestartAndGiveTheProjectsDefault) {
  Daemon daemon(options());
  auto cli = daemon.client();
  record_mixed(cli, 3);  // the next cycle is the 4th
  EXPECT_EQ(get_json(cli, "/api/v1/projects/p/settings"), json({{"full_every", 0}}));
  EXPECT_EQ(put_json(cli, "/api/v1/projects/p/settings", R"({"full_every": 4})"), json({{"full_every", 4}}));
  EXPECT_EQ(get_json(cli, "/api/v1/projects/p/settings"), json({{"full_every", 4}}));
  const json full = post_json(cli, kPrioritize, {{"tests", names_of(kMixed)}});
  EXPECT_EQ(full["full_every"], 4);
  EXPECT_EQ(full["full_run_reason"], "every 4th cycle runs everything: this is cycle 4");
  // The request overrides the project's default.
  EXPECT_FALSE(post_json(cli, kPrioritize, {{"tests", names_of(kMixed)}, {"full_every", 0}}).contains("full_run"));
  daemon.restart();
  auto again = daemon.client();
  EXPECT_EQ(get_json(again, "/api/v1/projects/p/settings"), json({{"full_every", 4}}));
  // PUT creates a project that has no cycle yet.
  EXPECT_EQ(put_json(again, "/api/v1/projects/fresh/settings", R"({"full_every": 1})"), json({{"full_every", 1}}));
  EXPECT_EQ(get_json(again, "/api/v1/projects/fresh/settings")["full_every"], 1);
}

TEST_P(DaemonSubsets, SettingsRefuseUnknownKeysAndBadValuesNamingThem) {
  Daemon daemon(options());
  auto cli = daemon.client();
  record_mixed(cli, 1);
  expect_refusal(put_json(cli, "/api/v1/projects/p/settings", R"({"full_every": 2, "fullevery": 3, "x": 1})", 400),
                 "unknown settings: fullevery, x");
  expect_refusal(put_json(cli, "/api/v1/projects/p/settings", R"({"full_every": 100001})", 400),
                 "full_every must be an integer in 0..100000, got 100001");
  expect_refusal(put_json(cli, "/api/v1/projects/p/settings", R"({"full_every": "5"})", 400), "full_every must be an integer");
  expect_refusal(put_json(cli, "/api/v1/projects/p/settings", R"({})", 400), "full_every is required");
  expect_refusal(put_json(cli, "/api/v1/projects/p/settings", R"([1])", 400), "must be a JSON object");
  const json broken = put_json(cli, "/api/v1/projects/p/settings", R"({"full_every":)", 400);
  EXPECT_EQ(broken["error"]["code"], "invalid_json");
  EXPECT_EQ(get_json(cli, "/api/v1/projects/p/settings")["full_every"], 0);  // nothing was written
  const auto post = cli.Post("/api/v1/projects/p/settings", R"({"full_every": 2})", "application/json");
  ASSERT_TRUE(post);
  EXPECT_EQ(post->status, 405);
  EXPECT_EQ(post->get_header_value("Allow"), "GET, HEAD, PUT");
}

TEST_P(DaemonSubsets, SettingsOfAnUnknownOrDeletedProjectAreNotFound) {
  Daemon daemon(options());
  auto cli = daemon.client();
  EXPECT_EQ(get_json(cli, "/api/v1/projects/nobody/settings", 404)["error"]["code"], "project_not_found");
  record_mixed(cli, 1);
  put_json(cli, "/api/v1/projects/p/settings", R"({"full_every": 7})");
  ASSERT_EQ(cli.Delete("/api/v1/projects/p")->status, 200);
  EXPECT_EQ(get_json(cli, "/api/v1/projects/p/settings", 404)["error"]["code"], "project_not_found");
  record_mixed(cli, 1);
  EXPECT_EQ(get_json(cli, "/api/v1/projects/p/settings")["full_every"], 0);  // deleted with the project
}

TEST_P(DaemonSubsets, TheDaemonsFullEveryIsTheDefaultOfProjectsWithoutASetting) {
  Daemon daemon(options(DaemonOptions::with_args({"--full-every", "2"})));
  auto cli = daemon.client();
  record_mixed(cli, 1);  // the next cycle is the 2nd
  const json full = post_json(cli, kPrioritize, {{"tests", names_of(kMixed)}});
  EXPECT_EQ(full["full_every"], 2);
  EXPECT_EQ(full["full_run_reason"], "every 2nd cycle runs everything: this is cycle 2");
  put_json(cli, "/api/v1/projects/p/settings", R"({"full_every": 0})");  // the project's own setting wins
  const json off = post_json(cli, kPrioritize, {{"tests", names_of(kMixed)}});
  EXPECT_FALSE(off.contains("full_every"));
  EXPECT_FALSE(off.contains("full_run"));
}

// The figures of GET subsets computed here from the orders the daemon served and the results posted.
struct Observed {
  double seconds = 0.0;
  std::vector<double> shares;  // of each failure, ascending
};

double caught_share(const std::vector<Observed>& cycles, double share, bool failures) {
  double caught = 0, all = 0;
  for (const auto& c : cycles) {
    if (failures) {
      for (double s : c.shares) caught += s <= share + 1e-9 ? 1 : 0;
      all += static_cast<double>(c.shares.size());
    } else {
      caught += c.shares.front() <= share + 1e-9 ? 1 : 0;
      all += 1;
    }
  }
  return caught / all;
}

json median_seconds(const std::vector<Observed>& cycles, double share) {
  std::vector<double> seconds;
  std::size_t missed = 0;
  for (const auto& c : cycles) {
    const bool caught = c.shares.front() <= share + 1e-9;
    missed += caught ? 0 : 1;
    seconds.push_back(caught ? c.shares.front() * c.seconds : std::numeric_limits<double>::infinity());
  }
  if (2 * missed > seconds.size()) return nullptr;
  std::sort(seconds.begin(), seconds.end());
  const std::size_t n = seconds.size();
  if (n % 2 == 1) return seconds[n / 2];
  if (std::isinf(seconds[n / 2])) return seconds[n / 2 - 1];
  return (seconds[n / 2 - 1] + seconds[n / 2]) / 2;
}

void expect_figures(const json& row, const std::vector<Observed>& cycles, double share) {
  EXPECT_NEAR(row["share"].get<double>(), share, 1e-12) << row.dump();
  EXPECT_NEAR(row["failing_cycles_caught"].get<double>(), caught_share(cycles, share, false), 1e-9) << row.dump();
  EXPECT_NEAR(row["failures_caught"].get<double>(), caught_share(cycles, share, true), 1e-9) << row.dump();
  const json median = median_seconds(cycles, share);
  if (median.is_null()) {
    EXPECT_TRUE(row["median_first_failure_seconds"].is_null()) << row.dump();
  } else {
    EXPECT_NEAR(row["median_first_failure_seconds"].get<double>(), median.get<double>(), 1e-9) << row.dump();
  }
  EXPECT_NEAR(row["time_saved"].get<double>(), 1 - share, 1e-12);
  double saved = 0;
  for (const auto& c : cycles) saved += (1 - share) * c.seconds;
  EXPECT_NEAR(row["seconds_saved"].get<double>(), saved / static_cast<double>(cycles.size()), 1e-9) << row.dump();
}

TEST_P(DaemonSubsets, SubsetsReportFiguresMatchThoseComputedFromTheServedOrders) {
  Daemon daemon(options());
  auto cli = daemon.client();
  std::map<std::string, double> suite;
  for (int k = 0; k < 10; ++k) suite[numbered("t", k)] = 1.0 + k;
  std::vector<Observed> failing;  // newest last
  for (int c = 0; c < 16; ++c) {
    const std::string id = numbered("c", c);
    std::set<std::string> fails;
    if (c % 4 != 3) {  // every 4th cycle passes and is left out of the report
      fails.insert(numbered("t", (c * 7) % 10));
      if (c % 3 == 0) fails.insert(numbered("t", (c * 3 + 1) % 10));
    }
    const auto order = strings(post_json(cli, kPrioritize, {{"tests", names_of(suite)}, {"cycle", id}})["order"]);
    post_json(cli, kCycles, cycle_body(id, suite, fails), 201);
    if (fails.empty()) continue;
    Observed o;
    o.seconds = 55.0;
    double spent = 0;
    for (const auto& t : order) {
      spent += suite.at(t);
      if (fails.contains(t)) o.shares.push_back(spent / 55.0);
    }
    failing.push_back(o);
  }
  ASSERT_EQ(failing.size(), 12u);
  const json all = get_json(cli, "/api/v1/projects/p/subsets");
  EXPECT_EQ(all["project"], "p");
  EXPECT_EQ(all["cycles"], 12);
  EXPECT_EQ(all["requested_cycles"], 50);
  ASSERT_EQ(all["shares"].size(), 4u);
  const double defaults[] = {0.1, 0.2, 0.3, 0.5};
  for (int k = 0; k < 4; ++k) expect_figures(all["shares"][k], failing, defaults[k]);
  ASSERT_EQ(all["confidence"].size(), 3u);
  const double targets[] = {0.8, 0.9, 0.95};
  for (int k = 0; k < 3; ++k) {
    const json& row = all["confidence"][k];
    EXPECT_EQ(row["confidence"], targets[k]);
    std::vector<double> firsts;
    for (const auto& c : failing) firsts.push_back(c.shares.front());
    std::sort(firsts.begin(), firsts.end());
    // The conformal rank ceil((n + 1) c) of n = 12 shares, the largest when that exceeds n.
    const std::size_t rank = std::min<std::size_t>(static_cast<std::size_t>(std::ceil(targets[k] * 13 - 1e-9)), 12);
    const double share = firsts[rank - 1];
    expect_figures(row, failing, share);
    EXPECT_GE(row["failing_cycles_caught"].get<double>(), targets[k]);
  }
  // The newest 8 failing cycles only; fewer than 10: the targets have no share, and say why.
  const json few = get_json(cli, "/api/v1/projects/p/subsets?shares=0.25,1&cycles=8");
  EXPECT_EQ(few["cycles"], 8);
  EXPECT_EQ(few["requested_cycles"], 8);
  const std::vector<Observed> newest(failing.end() - 8, failing.end());
  expect_figures(few["shares"][0], newest, 0.25);
  expect_figures(few["shares"][1], newest, 1.0);
  EXPECT_EQ(few["shares"][1]["failing_cycles_caught"], 1.0);
  for (const auto& row : few["confidence"]) {
    EXPECT_TRUE(row["share"].is_null());
    EXPECT_TRUE(row["failing_cycles_caught"].is_null());
    EXPECT_EQ(row["reason"], "8 failing cycles evaluated; a confidence target needs 10");
  }
}

TEST_P(DaemonSubsets, SubsetsRefusesBadParametersNamingThemAndUnknownProjects) {
  Daemon daemon(options());
  auto cli = daemon.client();
  EXPECT_EQ(get_json(cli, "/api/v1/projects/nobody/subsets", 404)["error"]["code"], "project_not_found");
  record_mixed(cli, 1);
  expect_refusal(get_json(cli, "/api/v1/projects/p/subsets?shares=0", 400), "shares[0] must be a number in (0, 1], got '0'");
  expect_refusal(get_json(cli, "/api/v1/projects/p/subsets?shares=0.1,1.5", 400), "shares[1] must be a number in (0, 1]");
  expect_refusal(get_json(cli, "/api/v1/projects/p/subsets?shares=0.1,,0.2", 400), "shares[1]");
  expect_refusal(get_json(cli, "/api/v1/projects/p/subsets?shares=a", 400), "shares[0]");
  std::string many = "0.1";
  for (int k = 0; k < 20; ++k) many += ",0.1";
  expect_refusal(get_json(cli, "/api/v1/projects/p/subsets?shares=" + many, 400), "shares may hold at most 20 values");
  expect_refusal(get_json(cli, "/api/v1/projects/p/subsets?cycles=0", 400), "cycles must be an integer in 1..1000");
  expect_refusal(get_json(cli, "/api/v1/projects/p/subsets?cycles=1001", 400), "cycles must be an integer in 1..1000");
  expect_refusal(get_json(cli, "/api/v1/projects/p/subsets?cycles=5&cycles=6", 400), "cycles may be given only once");
  // A project without failing cycles: no figure but the time saved.
  post_json(cli, "/api/v1/projects/q/cycles", cycle_body("c0", kMixed, {}), 201);
  const json empty = get_json(cli, "/api/v1/projects/q/subsets?shares=0.5");
  EXPECT_EQ(empty["cycles"], 0);
  EXPECT_EQ(empty["shares"][0]["time_saved"], 0.5);
  EXPECT_TRUE(empty["shares"][0]["failing_cycles_caught"].is_null());
}

TEST_P(DaemonSubsets, WritesOfSettingsNeedTheToken) {
  Daemon daemon(options(DaemonOptions::with_env({{"QPRIO_TOKEN", "s3cret-token-value"}})));
  auto anonymous = daemon.client();
  EXPECT_EQ(anonymous.Put("/api/v1/projects/p/settings", R"({"full_every": 2})", "application/json")->status, 401);
  auto cli = daemon.client("s3cret-token-value");
  EXPECT_EQ(cli.Put("/api/v1/projects/p/settings", R"({"full_every": 2})", "application/json")->status, 200);
  EXPECT_EQ(get_json(cli, "/api/v1/projects/p/settings")["full_every"], 2);
}

// qpriod copy (SQLite -> PostgreSQL -> SQLite) and qpriod backup carry the settings.
TEST(DaemonSubsetsCopy, SettingsAreCarriedByCopyAndBackup) {
  qprio::testing::TempDir dir;
  std::string source;
  {
    Daemon daemon;
    auto cli = daemon.client();
    record_mixed(cli, 2);
    put_json(cli, "/api/v1/projects/p/settings", R"({"full_every": 9})");
    daemon.stop();
    source = dir.file("source.db").string();
    std::filesystem::copy_file(daemon.db_path(), source);
  }
  const std::string postgres = PostgresCluster::shared().create_database();
  const auto there = run_qpriod({"copy", "--from", source, "--to", postgres});
  ASSERT_EQ(there.exit_code, 0) << there.output;
  {
    Daemon on_postgres(DaemonOptions::replica_of(postgres));
    auto cli = on_postgres.client();
    EXPECT_EQ(get_json(cli, "/api/v1/projects/p/settings")["full_every"], 9);
  }
  const std::string back = dir.file("back.db").string();
  ASSERT_EQ(run_qpriod({"copy", "--from", postgres, "--to", back}).exit_code, 0);
  const std::string backup = dir.file("backup.db").string();
  const auto taken = run_qpriod({"backup", "--db", back, "--to", backup});
  ASSERT_EQ(taken.exit_code, 0) << taken.output;
  DaemonOptions options;
  options.db = backup;
  Daemon on_backup(options);
  auto cli = on_backup.client();
  EXPECT_EQ(get_json(cli, "/api/v1/projects/p/settings")["full_every"], 9);
}

}  // namespace
