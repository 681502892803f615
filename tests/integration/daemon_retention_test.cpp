// Bounded storage and repair on a real qpriod and its real database file: --retain-cycles prunes the
// raw results of old cycles off the request path and leaves every order unchanged; /metrics counts
// what was pruned and never reports an unreadable database size as 0; a model or history blob
// corrupted on disk is rebuilt from the stored results (only the retained ones under retention).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "core/rl/rng.h"
#include "server/store/sqlite/connection.h"
#include "tests/support/api_calls.h"
#include "tests/support/daemon.h"
#include "tests/support/temp_dir.h"

using nlohmann::json;
using qprio::testing::Daemon;
using qprio::testing::DaemonOptions;
using qprio::testing::metric_value;
using qprio::testing::post;

namespace {

using namespace std::chrono_literals;

std::string padded(const char* prefix, int i) {
  std::string name(prefix);
  if (i < 10) name.push_back('0');
  return name.append(std::to_string(i));
}

// Cycle `c` of a seeded suite: 24 steady tests, 4 that exist only in cycles 0-4 (removed later) and
// 4 added from cycle 10. Posted in name order, the order the store reads them back in.
json cycle_body(int c, std::uint64_t seed = 12) {
  qprio::rl::Rng rng(seed * 1000 + static_cast<std::uint64_t>(c));
  std::vector<std::string> names;
  for (int k = 0; k < 24; ++k) names.push_back(padded("t", k));
  if (c < 5)
    for (int k = 0; k < 4; ++k) names.push_back(padded("old", k));
  if (c >= 10)
    for (int k = 0; k < 4; ++k) names.push_back(padded("new", k));
  std::sort(names.begin(), names.end());
  json results = json::array();
  for (std::size_t i = 0; i < names.size(); ++i) {
    const double p_fail = 0.03 + 0.3 * static_cast<double>(i % 5 == 2) + 0.2 * static_cast<double>(names[i][0] == 'n');
    const bool failed = rng.uniform() < p_fail;
    const double duration = 0.2 + static_cast<double>(i % 7) * 0.7 + rng.uniform() * 0.1;
    results.push_back({{"test", names[i]}, {"verdict", failed ? "failed" : "passed"}, {"duration", duration}});
  }
  return {{"cycle", padded("c", c)}, {"results", std::move(results)}};
}

json all_test_names() {
  json names = json::array();
  for (int k = 0; k < 24; ++k) names.push_back(padded("t", k));
  for (int k = 0; k < 4; ++k) names.push_back(padded("old", k));
  for (int k = 0; k < 4; ++k) names.push_back(padded("new", k));
  names.push_back("never-seen");
  return names;
}

json post_ok(httplib::Client& cli, const std::string& path, const json& body, int status) {
  auto res = post(cli, path, body);
  EXPECT_TRUE(res) << path;
  if (!res) return json();
  EXPECT_EQ(res->status, status) << path << " " << res->body;
  return json::parse(res->body);
}

json get_ok(httplib::Client& cli, const std::string& path) {
  auto res = cli.Get(path);
  EXPECT_TRUE(res) << path;
  if (!res) return json();
  EXPECT_EQ(res->status, 200) << path << " " << res->body;
  return json::parse(res->body);
}

// Waits (bounded) until the pruner has removed `rows` rows.
bool wait_for_pruned(httplib::Client& cli, double rows) {
  for (int i = 0; i < 400; ++i) {
    if (metric_value(cli, "qpriod_results_pruned_total") >= rows) return true;
    std::this_thread::sleep_for(25ms);
  }
  return false;
}

std::int64_t scalar(const std::filesystem::path& db, const std::string& sql) {
  qprio::store::ConnectionOptions options;
  options.read_only = true;
  qprio::store::Connection c(db, options);
  auto s = c.prepare(sql);
  EXPECT_TRUE(s.step()) << sql;
  return s.column_int(0);
}

std::string integrity(const std::filesystem::path& db) {
  qprio::store::ConnectionOptions options;
  options.read_only = true;
  qprio::store::Connection c(db, options);
  auto s = c.prepare("PRAGMA integrity_check");
  return s.step() ? std::string(s.column_text(0)) : "no answer";
}

// Overwrites a blob in the database file of a stopped daemon (the corruption a bad disk or a bad
// restore leaves behind).
void corrupt(const std::filesystem::path& db, const std::string& sql) {
  qprio::store::Connection c(db, qprio::store::ConnectionOptions{});
  c.exec(sql);
  EXPECT_EQ(c.changes(), 1) << sql;
}

std::size_t cycle_results_count(const json& body) { return body.value("results", json::array()).size(); }

constexpr int kCycles = 30;
constexpr int kRetain = 3;

TEST(DaemonRetention, PrunedHistoryGivesTheSameOrdersAsAFullOne) {
  Daemon full(DaemonOptions::with_args({"--retain-cycles", "0"}));
  Daemon bounded(DaemonOptions::with_args({"--retain-cycles", std::to_string(kRetain)}));
  auto full_cli = full.client();
  auto bounded_cli = bounded.client();
  std::size_t posted_rows = 0;
  for (int c = 0; c < kCycles; ++c) {
    // The served order of each cycle, then its verdicts: the replay a CI pipeline makes.
    const json ask = {{"tests", all_test_names()}, {"cycle", padded("c", c)}};
    const json a = post_ok(full_cli, "/api/v1/projects/p/prioritize", ask, 200);
    const json b = post_ok(bounded_cli, "/api/v1/projects/p/prioritize", ask, 200);
    ASSERT_EQ(a["order"], b["order"]) << "cycle " << c;
    const json body = cycle_body(c);
    posted_rows += body["results"].size();
    const json stored_a = post_ok(full_cli, "/api/v1/projects/p/cycles", body, 201);
    const json stored_b = post_ok(bounded_cli, "/api/v1/projects/p/cycles", body, 201);
    ASSERT_EQ(stored_a, stored_b) << "cycle " << c;  // same evaluation, same model version
  }
  std::size_t kept_rows = 0;
  for (int c = kCycles - kRetain; c < kCycles; ++c) kept_rows += cycle_body(c)["results"].size();
  const double pruned_rows = static_cast<double>(posted_rows - kept_rows);
  ASSERT_TRUE(wait_for_pruned(bounded_cli, pruned_rows)) << bounded.log();
  EXPECT_EQ(metric_value(bounded_cli, "qpriod_results_pruned_total"), pruned_rows);
  EXPECT_EQ(metric_value(bounded_cli, "qpriod_cycles_pruned_total"), kCycles - kRetain);
  EXPECT_EQ(metric_value(full_cli, "qpriod_results_pruned_total"), 0);
  EXPECT_GT(metric_value(bounded_cli, "qpriod_database_size_bytes"), 0);

  // The file holds exactly the newest cycles' results; every cycle row, evaluation and test stays.
  EXPECT_EQ(scalar(bounded.db_path(), "SELECT count(*) FROM results"), static_cast<std::int64_t>(kept_rows));
  EXPECT_EQ(scalar(bounded.db_path(), "SELECT count(*) FROM cycles"), kCycles);
  EXPECT_EQ(scalar(bounded.db_path(), "SELECT count(*) FROM evaluations"), kCycles);
  EXPECT_EQ(scalar(full.db_path(), "SELECT count(*) FROM results"), static_cast<std::int64_t>(posted_rows));
  EXPECT_EQ(integrity(bounded.db_path()), "ok");

  // An old cycle is still readable: counts and a clear mark instead of its results.
  const json old_cycle = get_ok(bounded_cli, "/api/v1/projects/p/cycles/c00");
  EXPECT_EQ(old_cycle["results_pruned"], true);
  EXPECT_EQ(cycle_results_count(old_cycle), 0u);
  EXPECT_EQ(old_cycle["tests"], cycle_body(0)["results"].size());
  const json newest = get_ok(bounded_cli, padded("/api/v1/projects/p/cycles/c", kCycles - 1));
  EXPECT_EQ(newest["results_pruned"], false);
  EXPECT_EQ(newest, get_ok(full_cli, padded("/api/v1/projects/p/cycles/c", kCycles - 1)));
  // Project summary and evaluations do not depend on raw results.
  EXPECT_EQ(get_ok(bounded_cli, "/api/v1/projects/p"), get_ok(full_cli, "/api/v1/projects/p"));
  EXPECT_EQ(get_ok(bounded_cli, "/api/v1/projects/p/evaluation?limit=1000"),
            get_ok(full_cli, "/api/v1/projects/p/evaluation?limit=1000"));
  // A retry of a pruned cycle is still recognised as the same cycle.
  EXPECT_EQ(post_ok(bounded_cli, "/api/v1/projects/p/cycles", cycle_body(1), 200),
            post_ok(full_cli, "/api/v1/projects/p/cycles", cycle_body(1), 200));

  // After a restart the model comes from the file: still the same orders.
  ASSERT_EQ(bounded.stop(), 0) << bounded.log();
  bounded.restart();
  auto again = bounded.client();
  const json ask = {{"tests", all_test_names()}};
  EXPECT_EQ(post_ok(again, "/api/v1/projects/p/prioritize", ask, 200)["order"],
            post_ok(full_cli, "/api/v1/projects/p/prioritize", ask, 200)["order"]);
  EXPECT_EQ(get_ok(again, "/api/v1/projects/p/prioritize"), get_ok(full_cli, "/api/v1/projects/p/prioritize"));
  EXPECT_EQ(metric_value(again, "qpriod_results_pruned_total"), 0);  // nothing left to prune at start
}

TEST(DaemonRetention, PrunesAtStartUpWhatAnEarlierRunKept) {
  Daemon daemon(DaemonOptions::with_args({"--retain-cycles", "0"}));
  {
    auto cli = daemon.client();
    for (int c = 0; c < 8; ++c) post_ok(cli, "/api/v1/projects/p/cycles", cycle_body(c), 201);
  }
  ASSERT_EQ(daemon.stop(), 0);
  const auto dir = daemon.dir();
  // The same file under a daemon with retention: pruned without any new cycle.
  Daemon bounded([&] {
    auto o = DaemonOptions::with_args({"--retain-cycles", "2"});
    o.dir = dir;
    return o;
  }());
  auto cli = bounded.client();
  std::size_t rows = 0;
  for (int c = 0; c < 6; ++c) rows += cycle_body(c)["results"].size();
  ASSERT_TRUE(wait_for_pruned(cli, static_cast<double>(rows))) << bounded.log();
  EXPECT_EQ(metric_value(cli, "qpriod_cycles_pruned_total"), 6);
  EXPECT_NE(bounded.log().find("pruned old results"), std::string::npos) << bounded.log();
  EXPECT_EQ(get_ok(cli, "/api/v1/projects/p/cycles/c05")["results_pruned"], true);
  EXPECT_EQ(get_ok(cli, "/api/v1/projects/p/cycles/c06")["results_pruned"], false);
}

TEST(DaemonRetention, DefaultIsLoggedAtStartUp) {
  Daemon daemon;
  EXPECT_NE(daemon.log().find("retain_cycles=2000"), std::string::npos) << daemon.log();
}

TEST(DaemonMetrics, UnreadableDatabaseSizeIsLoggedAndNotReportedAsZero) {
  Daemon daemon;
  auto cli = daemon.client();
  post_ok(cli, "/api/v1/projects/p/cycles", cycle_body(0), 201);
  EXPECT_GT(metric_value(cli, "qpriod_database_size_bytes"), 0);
  std::filesystem::remove(daemon.db_path());
  auto res = cli.Get("/metrics");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);  // the scrape still answers...
  EXPECT_EQ(res->body.find("\nqpriod_database_size_bytes "), std::string::npos) << res->body;  // ...without a false 0
  const std::string log = daemon.log();
  EXPECT_NE(log.find("database size unavailable"), std::string::npos) << log;
  EXPECT_NE(log.find(daemon.db_path().string()), std::string::npos) << log;
}

// Posts cycles 0..n-1 and returns the order the daemon then gives for every test name.
json post_cycles_and_rank(httplib::Client& cli, int first, int last) {
  for (int c = first; c < last; ++c) post_ok(cli, "/api/v1/projects/p/cycles", cycle_body(c), 201);
  return post_ok(cli, "/api/v1/projects/p/prioritize", {{"tests", all_test_names()}}, 200)["order"];
}

TEST(DaemonRepair, CorruptModelBlobIsRebuiltFromStoredResults) {
  Daemon daemon;
  json before;
  {
    auto cli = daemon.client();
    before = post_cycles_and_rank(cli, 0, 12);
  }
  ASSERT_EQ(daemon.stop(), 0);
  corrupt(daemon.db_path(), "UPDATE model_checkpoints SET model_blob = x'00112233445566778899' WHERE project_id = 1");
  daemon.restart();
  auto cli = daemon.client();
  auto res = cli.Post("/api/v1/projects/p/prioritize", json({{"tests", all_test_names()}}).dump(), "application/json");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body << daemon.log();  // was 500 for this project forever
  // Replaying the same cycles in the same order trains the same model.
  EXPECT_EQ(json::parse(res->body)["order"], before);
  EXPECT_EQ(json::parse(res->body)["model_version"], 13);  // the repair is a new model version
  const std::string log = daemon.log();
  EXPECT_NE(log.find("project model rebuilt from stored results"), std::string::npos) << log;
  EXPECT_NE(log.find("cycles_replayed=12"), std::string::npos) << log;
  // The repaired model was written back: training continues and no second repair happens.
  post_ok(cli, "/api/v1/projects/p/cycles", cycle_body(12), 201);
  ASSERT_EQ(daemon.stop(), 0);
  const std::size_t earlier_log = daemon.log().size();  // the log file runs on across restarts
  daemon.restart();
  auto after = daemon.client();
  EXPECT_EQ(get_ok(after, "/api/v1/projects/p")["model_version"], 14);
  EXPECT_EQ(daemon.log().find("project model rebuilt", earlier_log), std::string::npos) << daemon.log();
  EXPECT_EQ(integrity(daemon.db_path()), "ok");
}

TEST(DaemonRepair, CorruptHistoryBlobIsRebuiltFromStoredResults) {
  Daemon daemon;
  json before;
  {
    auto cli = daemon.client();
    before = post_cycles_and_rank(cli, 0, 9);
  }
  ASSERT_EQ(daemon.stop(), 0);
  corrupt(daemon.db_path(),
          "UPDATE test_histories SET history = x'ffff' WHERE test_id = (SELECT id FROM tests WHERE name = 't03')");
  daemon.restart();
  auto cli = daemon.client();
  // A cycle post is what loads the model first here: it too must not fail.
  const json stored = post_ok(cli, "/api/v1/projects/p/cycles", cycle_body(9), 201);
  EXPECT_EQ(stored["model_version"], 11);  // 9 cycles, the repair (10), this cycle (11)
  EXPECT_NE(daemon.log().find("project model rebuilt from stored results"), std::string::npos) << daemon.log();
  // Same history as a daemon that never lost anything.
  Daemon clean;
  auto clean_cli = clean.client();
  EXPECT_EQ(post_cycles_and_rank(clean_cli, 0, 10),
            post_ok(cli, "/api/v1/projects/p/prioritize", {{"tests", all_test_names()}}, 200)["order"]);
}

TEST(DaemonRepair, WithRetentionTheRebuildLearnsOnlyTheRetainedCycles) {
  constexpr int kPosted = 14;
  constexpr int kKept = 4;
  Daemon bounded(DaemonOptions::with_args({"--retain-cycles", std::to_string(kKept)}));
  {
    auto cli = bounded.client();
    post_cycles_and_rank(cli, 0, kPosted);
    std::size_t rows = 0;
    for (int c = 0; c < kPosted - kKept; ++c) rows += cycle_body(c)["results"].size();
    ASSERT_TRUE(wait_for_pruned(cli, static_cast<double>(rows))) << bounded.log();
  }
  ASSERT_EQ(bounded.stop(), 0);
  corrupt(bounded.db_path(), "UPDATE model_checkpoints SET model_blob = x'51505249' WHERE project_id = 1");
  bounded.restart();
  auto cli = bounded.client();
  const json repaired = post_ok(cli, "/api/v1/projects/p/prioritize", {{"tests", all_test_names()}}, 200);
  const std::string log = bounded.log();
  EXPECT_NE(log.find("cycles_replayed=4"), std::string::npos) << log;
  EXPECT_NE(log.find("cycles_without_results=10"), std::string::npos) << log;
  // What a daemon knows that only ever saw the retained cycles.
  Daemon fresh(DaemonOptions::with_args({"--retain-cycles", "0"}));
  auto fresh_cli = fresh.client();
  EXPECT_EQ(post_cycles_and_rank(fresh_cli, kPosted - kKept, kPosted), repaired["order"]);
  // The evaluations and counts of the pruned cycles stay; training goes on.
  EXPECT_EQ(get_ok(cli, "/api/v1/projects/p")["cycles"], kPosted);
  post_ok(cli, "/api/v1/projects/p/cycles", cycle_body(kPosted), 201);
}

}  // namespace
