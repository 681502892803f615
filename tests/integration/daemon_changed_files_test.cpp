// Changed files through a real qpriod: on prioritize (kept with the served order of a cycle id) and on
// the POST of a cycle, with a result's `file`. The agent tells apart tests that fail in turns, each
// when its own source file changed; a test whose own file changed comes ahead of tests that never
// failed once the project has such evidence; the change evidence survives a restart; changed files are
// part of a cycle's content (same: 200 replay, different: 409), GET cycle answers them, bad values are
// a 400 naming the entry with nothing stored; the dashboard's series and next order read them.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <string>
#include <vector>

#include "server/store/sqlite/connection.h"
#include "tests/support/sqlite_file.h"
#include "tests/support/api_calls.h"
#include "tests/support/daemon.h"

using nlohmann::json;
using qprio::testing::Daemon;
using qprio::testing::DaemonBackend;
using qprio::testing::DaemonBackendTest;
using qprio::testing::ok_body;
using qprio::testing::post;

namespace {

// Names built by appending: "literal" + std::string trips GCC 12's false -Wrestrict.
std::string cat(std::string a, const std::string& b) { return a.append(b); }

json get_body(httplib::Client& cli, const std::string& path, int status = 200) { return ok_body(cli.Get(path), status); }

std::string project_path(const std::string& project, const std::string& rest) {
  return cat(cat("/api/v1/projects/", project), rest);
}

// Two tests that fail in turns, each in the cycle that changed its own source file, among fillers that
// never fail. Path-like ids: "tests/test_alpha.py::test_one" owns tests/test_alpha.py, and src/alpha.py
// shares its stem. The fillers sort before alpha and beta, so the order tests are first learned in (their
// ids in the prioritizer, by which the change evidence names them) is not their name order.
const std::string kAlpha = "tests/test_alpha.py::test_one";
const std::string kBeta = "tests/test_beta.py::test_two";
std::vector<std::string> suite() {
  std::vector<std::string> tests = {kAlpha, kBeta};
  for (int i = 0; i < 8; ++i) tests.push_back(cat(cat("tests/test_aaa_filler", std::to_string(i)), ".py::test_f"));
  return tests;
}

json results_of(const std::vector<std::string>& tests, const std::string& failing) {
  json results = json::array();
  for (const auto& t : tests) results.push_back({{"test", t}, {"verdict", t == failing ? "failed" : "passed"}, {"duration", 1.0}});
  return results;
}

// Cycle k's change: alpha's source in even cycles, beta's in odd ones, and a file every change touches.
json changes_of(int k) { return json::array({k % 2 == 0 ? "src/alpha.py" : "src/beta.py", "README.md"}); }
const std::string& failing_in(int k) { return k % 2 == 0 ? kAlpha : kBeta; }

enum class ChangesOn { prioritize, post };

// Runs `cycles` cycles of the alternating scenario on `project`; the changes travel on the prioritize
// call of the cycle id (the POST then carries none) or on the POST. Returns the first test of each
// cycle's order as qprio ranked it with the cycle's changes, before learning the cycle.
std::vector<std::string> alternate(httplib::Client& cli, const std::string& project, int cycles, ChangesOn on) {
  const auto tests = suite();
  std::vector<std::string> firsts;
  for (int k = 0; k < cycles; ++k) {
    const std::string id = cat("c", std::to_string(k));
    json ask = {{"tests", tests}, {"changed_files", changes_of(k)}};
    if (on == ChangesOn::prioritize) ask["cycle"] = id;
    const json order = ok_body(post(cli, project_path(project, "/prioritize"), ask), 200);
    firsts.push_back(order.at("order").at(0).get<std::string>());
    json cycle = {{"cycle", id}, {"results", results_of(tests, failing_in(k))}};
    if (on == ChangesOn::post) cycle["changed_files"] = changes_of(k);
    ok_body(post(cli, project_path(project, "/cycles"), cycle), 201);
  }
  return firsts;
}

class ChangedFilesDaemon : public DaemonBackendTest {};
INSTANTIATE_DAEMON_BACKENDS(ChangedFilesDaemon);

// The core needs three cycles of such evidence (measured: from the fourth cycle on, every order puts the
// test whose file changed first); the test asks it of cycles 5 to 12.
TEST_P(ChangedFilesDaemon, TestsFailingInTurnsWithTheirOwnFilesAreToldApartWhicheverWayTheChangesCame) {
  Daemon daemon(options());
  auto cli = daemon.client();
  for (const ChangesOn on : {ChangesOn::prioritize, ChangesOn::post}) {
    const std::string project = on == ChangesOn::prioritize ? "via-prioritize" : "via-post";
    SCOPED_TRACE(project);
    const auto firsts = alternate(cli, project, 12, on);
    for (int k = 4; k < 12; ++k) EXPECT_EQ(firsts[static_cast<std::size_t>(k)], failing_in(k)) << "cycle " << k;
    // Without the change, history alone cannot know whose turn it is: the next order is the same
    // whichever file changes, unless the change says it.
    const json with_alpha = ok_body(post(cli, project_path(project, "/prioritize"),
                                         {{"tests", suite()}, {"changed_files", changes_of(0)}}),
                                    200);
    const json with_beta = ok_body(post(cli, project_path(project, "/prioritize"),
                                        {{"tests", suite()}, {"changed_files", changes_of(1)}}),
                                   200);
    EXPECT_EQ(with_alpha.at("order").at(0), kAlpha);
    EXPECT_EQ(with_beta.at("order").at(0), kBeta);
    // The cycles were evaluated with their changes, which moved the model's order.
    const json series = get_body(cli, project_path(project, "/series"));
    ASSERT_EQ(series.at("cycles").size(), 12u);
    for (const json& c : series.at("cycles")) EXPECT_EQ(c.at("changed_files"), 2);
    EXPECT_TRUE(std::any_of(series.at("cycles").begin(), series.at("cycles").end(),
                            [](const json& c) { return c.at("change_moved_order") == true; }));
    // Both ways, as the daemon stores it: not before the evidence of three cycles, then on every cycle (the
    // change is what tells the turns apart).
    for (std::size_t k = 0; k < 12; ++k)
      EXPECT_EQ(series.at("cycles").at(k).at("change_moved_order"), k >= 3) << series.at("cycles").at(k).dump();
    // GET cycle answers each cycle's changed files, from the served order when the POST had none.
    const json cycle = get_body(cli, project_path(project, "/cycles/c3"));
    EXPECT_EQ(cycle.at("changed_files"), (json::array({"README.md", "src/beta.py"})));
  }
}

// 40 cycles: the evidence's stored checkpoint of cycle 32 (kEvidenceCheckpointCycles) and the 8 cycles
// after it, replayed from their rows on load, make the restarted model.
TEST_P(ChangedFilesDaemon, ARestartKeepsTheChangeEvidenceAndTheSameOrder) {
  Daemon daemon(options());
  auto cli = daemon.client();
  alternate(cli, "p", 40, ChangesOn::post);
  const json ask_alpha = {{"tests", suite()}, {"changed_files", changes_of(0)}};
  const json ask_beta = {{"tests", suite()}, {"changed_files", changes_of(1)}};
  const json before_alpha = ok_body(post(cli, project_path("p", "/prioritize"), ask_alpha), 200);
  const json before_beta = ok_body(post(cli, project_path("p", "/prioritize"), ask_beta), 200);
  ASSERT_EQ(before_alpha.at("order").at(0), kAlpha);
  ASSERT_EQ(before_beta.at("order").at(0), kBeta);
  daemon.restart();
  auto again = daemon.client();
  EXPECT_EQ(ok_body(post(again, project_path("p", "/prioritize"), ask_alpha), 200).at("order"), before_alpha.at("order"));
  EXPECT_EQ(ok_body(post(again, project_path("p", "/prioritize"), ask_beta), 200).at("order"), before_beta.at("order"));
  // The evidence still names the tests it was learned for (ids in the prioritizer are kept across the
  // restart; restored in name order, beta's co-failures would land on a filler).
  json pending = ask_beta;
  pending["cycle"] = "c40";
  ok_body(post(again, project_path("p", "/prioritize"), pending), 200);
  const json next = get_body(again, project_path("p", "/next"));
  for (const json& e : next.at("order")) {
    if (e.at("test") == kBeta) {
      EXPECT_EQ(e.at("reasons"), (json::array({"its file changed", "failed 20 of the 20 times src/beta.py changed"})));
    } else if (e.at("test") == kAlpha) {
      EXPECT_EQ(e.at("co_failure").at("key"), "README.md") << e.dump();
    } else {
      EXPECT_TRUE(e.at("co_failure").is_null()) << e.dump();
    }
  }
  // And it keeps learning from there: one more cycle commits and the evidence still decides.
  ok_body(post(again, project_path("p", "/cycles"),
               {{"cycle", "c40"}, {"results", results_of(suite(), failing_in(40))}, {"changed_files", changes_of(40)}}),
          201);
  EXPECT_EQ(ok_body(post(again, project_path("p", "/prioritize"), ask_beta), 200).at("order").at(0), kBeta);
}

TEST_P(ChangedFilesDaemon, ChangedFilesArePartOfACyclesContent) {
  Daemon daemon(options());
  auto cli = daemon.client();
  const json results = results_of({"a", "b"}, "b");
  const json first = {{"cycle", "c1"}, {"results", results}, {"changed_files", {"src/x.c", "src/y.c"}}};
  ok_body(post(cli, project_path("p", "/cycles"), first), 201);
  // The same set in another order, with a duplicate: a replay.
  ok_body(post(cli, project_path("p", "/cycles"),
               {{"cycle", "c1"}, {"results", results}, {"changed_files", {"src/y.c", "src/x.c", "src/y.c"}}}),
          200);
  // Other files, or none: a different cycle under the same id.
  for (const json& files : {json::array({"src/x.c"}), json::array()}) {
    const json answer =
        ok_body(post(cli, project_path("p", "/cycles"), {{"cycle", "c1"}, {"results", results}, {"changed_files", files}}),
                409);
    EXPECT_EQ(answer.at("error").at("code"), "cycle_conflict");
  }
  const json stored = get_body(cli, project_path("p", "/cycles/c1"));
  EXPECT_EQ(stored.at("changed_files"), (json::array({"src/x.c", "src/y.c"})));
  // A cycle posted without any has none, also in GET cycle.
  ok_body(post(cli, project_path("p", "/cycles"), {{"cycle", "c2"}, {"results", results}}), 201);
  EXPECT_EQ(get_body(cli, project_path("p", "/cycles/c2")).at("changed_files"), json::array());
}

TEST_P(ChangedFilesDaemon, APostsOwnChangedFilesWinOverTheServedOrders) {
  Daemon daemon(options());
  auto cli = daemon.client();
  ok_body(post(cli, project_path("p", "/prioritize"),
               {{"tests", {"a", "b"}}, {"cycle", "c1"}, {"changed_files", {"served/one.c", "served/two.c"}}}),
          200);
  ok_body(post(cli, project_path("p", "/cycles"),
               {{"cycle", "c1"}, {"results", results_of({"a", "b"}, "a")}, {"changed_files", {"posted.c"}}}),
          201);
  EXPECT_EQ(get_body(cli, project_path("p", "/cycles/c1")).at("changed_files"), json::array({"posted.c"}));
  ok_body(post(cli, project_path("p", "/prioritize"),
               {{"tests", {"a", "b"}}, {"cycle", "c2"}, {"changed_files", {"served/two.c", "served/one.c"}}}),
          200);
  ok_body(post(cli, project_path("p", "/cycles"), {{"cycle", "c2"}, {"results", results_of({"a", "b"}, "a")}}), 201);
  EXPECT_EQ(get_body(cli, project_path("p", "/cycles/c2")).at("changed_files"),
            (json::array({"served/one.c", "served/two.c"})));
}

TEST_P(ChangedFilesDaemon, BadChangedFilesAndFilesAreRefusedNamingTheEntryAndNothingIsStored) {
  Daemon daemon(options());
  auto cli = daemon.client();
  const auto expect_400 = [&](const std::string& path, const json& body, const std::string& message_start) {
    const json answer = ok_body(post(cli, path, body), 400);
    ASSERT_TRUE(answer.contains("error")) << answer.dump();
    EXPECT_EQ(answer.at("error").at("code"), "invalid_request");
    EXPECT_EQ(answer.at("error").at("message").get<std::string>().rfind(message_start, 0), 0u) << answer.dump();
  };
  const json bad_entries = json::array({"a.c", "b.c", "c.c", ""});
  expect_400(project_path("p", "/cycles"), {{"cycle", "c1"}, {"results", results_of({"a"}, "")}, {"changed_files", bad_entries}},
             "changed_files[3] must be 1 to 4096 bytes of valid UTF-8");
  expect_400(project_path("p", "/prioritize"), {{"tests", {"a"}}, {"cycle", "c1"}, {"changed_files", bad_entries}},
             "changed_files[3] must be 1 to 4096 bytes of valid UTF-8");
  expect_400(project_path("p", "/prioritize"), {{"tests", {"a"}}, {"cycle", "c1"}, {"changed_files", {"a", "b", "c", 4}}},
             "changed_files[3] must be a string");
  expect_400(project_path("p", "/prioritize"), {{"tests", {"a"}}, {"changed_files", std::string(5000, 'x')}},
             "changed_files must be an array");
  json results = json::array();
  for (int i = 0; i < 6; ++i) results.push_back({{"test", cat("t", std::to_string(i))}, {"verdict", "passed"}, {"duration", 1}});
  results[5]["file"] = std::string(4097, 'f');
  expect_400(project_path("p", "/cycles"), {{"cycle", "c1"}, {"results", results}},
             "results[5].file must be 1 to 4096 bytes of valid UTF-8");
  // Nothing was stored: not the project, not a served order.
  EXPECT_EQ(get_body(cli, "/api/v1/projects/p", 404).at("error").at("code"), "project_not_found");
}

TEST_P(ChangedFilesDaemon, TheNextOrderReadsThePendingServedChangeAndSaysWhy) {
  Daemon daemon(options());
  auto cli = daemon.client();
  alternate(cli, "p", 8, ChangesOn::post);
  // Nothing served and pending yet: no change, no change reasons.
  json next = get_body(cli, project_path("p", "/next"));
  EXPECT_TRUE(next.at("pending_cycle").is_null());
  EXPECT_EQ(next.at("changed_files"), 0);
  for (const json& e : next.at("order")) EXPECT_EQ(e.at("reasons"), json::array());
  // Cycle c8 was served with beta's change and is not posted yet: the next order ranks with it.
  ok_body(post(cli, project_path("p", "/prioritize"), {{"tests", suite()}, {"cycle", "c8"}, {"changed_files", changes_of(1)}}),
          200);
  next = get_body(cli, project_path("p", "/next"));
  EXPECT_EQ(next.at("pending_cycle"), "c8");
  EXPECT_EQ(next.at("changed_files"), 2);
  const json& top = next.at("order").at(0);
  EXPECT_EQ(top.at("test"), kBeta);
  EXPECT_EQ(top.at("file_changed"), true);
  const auto reasons = top.at("reasons").get<std::vector<std::string>>();
  ASSERT_FALSE(reasons.empty());
  EXPECT_EQ(reasons[0], "its file changed");
  ASSERT_TRUE(top.at("co_failure").is_object()) << top.dump();
  // Beta failed in every cycle that changed src/beta.py (four of the eight), and in none of the others.
  EXPECT_EQ(top.at("co_failure").at("key"), "src/beta.py");
  ASSERT_EQ(reasons.size(), 2u);
  EXPECT_EQ(reasons[1], "failed 4 of the 4 times src/beta.py changed");
  // Once c8 is posted, nothing is pending.
  ok_body(post(cli, project_path("p", "/cycles"), {{"cycle", "c8"}, {"results", results_of(suite(), kBeta)}}), 201);
  EXPECT_TRUE(get_body(cli, project_path("p", "/next")).at("pending_cycle").is_null());
}

// An undecodable change-evidence blob goes the way of any undecodable model blob: the project is rebuilt
// from its stored cycles, their changed files included, so the rebuilt evidence ranks as before.
TEST(ChangedFilesDaemonRepair, AnUndecodableChangeEvidenceBlobIsRebuiltFromTheStoredCycles) {
  Daemon daemon;
  const json ask = {{"tests", suite()}, {"changed_files", changes_of(1)}};
  json before;
  {
    auto cli = daemon.client();
    alternate(cli, "p", 8, ChangesOn::post);
    before = ok_body(post(cli, project_path("p", "/prioritize"), ask), 200).at("order");
    ASSERT_EQ(before.at(0), kBeta);
  }
  ASSERT_EQ(daemon.stop(), 0);
  {
    qprio::store::Connection c(daemon.db_path(), qprio::store::ConnectionOptions{});
    // Eight cycles: no checkpoint yet (kEvidenceCheckpointCycles), so this is the only stored blob.
    c.exec("INSERT OR REPLACE INTO change_evidence (project_id, evidence, seq, updated_at)"
           " VALUES (1, x'00112233445566778899', 0, 0)");
    ASSERT_EQ(c.changes(), 1);
  }
  daemon.restart();
  auto cli = daemon.client();
  const json answer = ok_body(post(cli, project_path("p", "/prioritize"), ask), 200);
  EXPECT_EQ(answer.at("order"), before) << daemon.log();
  EXPECT_EQ(answer.at("model_version"), 9);  // the repair is a new model version
  EXPECT_NE(daemon.log().find("project model rebuilt from stored results"), std::string::npos) << daemon.log();
}

// Stored results do not keep a test's reported `file`; a repair reads it from the stored histories, so the
// rebuilt model still knows which test a changed file owns and the test views still show it.
TEST(ChangedFilesDaemonRepair, ARepairKeepsEachTestsReportedFile) {
  Daemon daemon;
  const std::vector<std::string> tests = {"Suite.alpha", "Suite.beta", "Suite.gamma", "Suite.delta"};
  const std::vector<std::string> files = {"pkg/one.py", "pkg/two.py", "pkg/three.py", "pkg/four.py"};
  {
    auto cli = daemon.client();
    for (int k = 0; k < 12; ++k) {
      const std::size_t failing = static_cast<std::size_t>(k % 2);
      json results = json::array();
      for (std::size_t i = 0; i < tests.size(); ++i)
        results.push_back({{"test", tests[i]}, {"verdict", i == failing ? "failed" : "passed"}, {"duration", 1.0}, {"file", files[i]}});
      ok_body(post(cli, project_path("p", "/cycles"),
                   {{"cycle", cat("c", std::to_string(k))}, {"results", results}, {"changed_files", json::array({files[failing]})}}),
              201);
    }
    ASSERT_EQ(get_body(cli, project_path("p", "/tests/Suite.beta")).at("file"), "pkg/two.py");
  }
  ASSERT_EQ(daemon.stop(), 0);
  {
    qprio::store::Connection c(daemon.db_path(), qprio::store::ConnectionOptions{});
    c.exec("UPDATE model_checkpoints SET model_blob = x'00112233445566778899'");
    ASSERT_EQ(c.changes(), 1);
  }
  daemon.restart();
  auto cli = daemon.client();
  const json answer = ok_body(post(cli, project_path("p", "/prioritize"), {{"tests", tests}, {"changed_files", {"pkg/two.py"}}}), 200);
  EXPECT_NE(daemon.log().find("project model rebuilt from stored results"), std::string::npos) << daemon.log();
  EXPECT_EQ(answer.at("order").at(0), "Suite.beta") << answer.dump();
  for (std::size_t i = 0; i < tests.size(); ++i)
    EXPECT_EQ(get_body(cli, project_path("p", cat("/tests/", tests[i]))).at("file"), files[i]);
}

// Between checkpoints a commit stores only the model's delta on the cycle's row (server/service/
// project_model.h). A real daemon restarted over such a log ranks as before and keeps learning; a delta
// damaged on disk is repaired like a damaged blob, to the same order.
TEST(ChangedFilesDaemonModelDeltas, ARestartOverStoredDeltasRanksAsBeforeAndADamagedDeltaIsRepaired) {
  Daemon daemon;
  std::vector<std::string> tests;
  for (int i = 0; i < 60; ++i) tests.push_back(cat(cat("tests/test_m", std::to_string(i % 6)), cat(".py::test_", std::to_string(i))));
  const auto cycle_of = [&](int k) {
    json results = json::array();
    for (int i = 0; i < 60; ++i) {
      const bool fails = (i * 7 + k * 3) % 13 == 0 || i % 9 == k % 9;
      results.push_back({{"test", tests[static_cast<std::size_t>(i)]}, {"verdict", fails ? "failed" : "passed"},
                         {"duration", 0.1 + static_cast<double>((i * 13 + k) % 17)}});
    }
    return json{{"cycle", cat("c", std::to_string(k))},
                {"results", results},
                {"changed_files", json::array({cat(cat("src/m", std::to_string(k % 6)), ".py"), "README.md"})}};
  };
  const json ask = {{"tests", tests}, {"changed_files", json::array({"src/m2.py"})}};
  json before;
  {
    auto cli = daemon.client();
    for (int k = 0; k < 40; ++k) ok_body(post(cli, project_path("p", "/cycles"), cycle_of(k)), 201);
    before = ok_body(post(cli, project_path("p", "/prioritize"), ask), 200).at("order");
  }
  ASSERT_EQ(daemon.stop(), 0);
  {
    qprio::store::Connection c(daemon.db_path(), qprio::store::ConnectionOptions{});
    ASSERT_GE(qprio::testing::count_rows(c, "SELECT count(*) FROM cycles WHERE model_delta IS NOT NULL"), 2);
  }
  daemon.restart();
  {
    auto cli = daemon.client();
    EXPECT_EQ(ok_body(post(cli, project_path("p", "/prioritize"), ask), 200).at("order"), before);
    EXPECT_EQ(daemon.log().find("project model rebuilt from stored results"), std::string::npos) << daemon.log();
    ok_body(post(cli, project_path("p", "/cycles"), cycle_of(40)), 201);
    before = ok_body(post(cli, project_path("p", "/prioritize"), ask), 200).at("order");
  }
  ASSERT_EQ(daemon.stop(), 0);
  {
    qprio::store::Connection c(daemon.db_path(), qprio::store::ConnectionOptions{});
    // The newest stored delta (one the load reads: after the checkpoint), cut to its header.
    c.exec("UPDATE cycles SET model_delta = x'5150524401000000' WHERE seq = (SELECT max(seq) FROM cycles"
           " WHERE model_delta IS NOT NULL)");
    ASSERT_EQ(c.changes(), 1);
  }
  daemon.restart();
  auto cli = daemon.client();
  EXPECT_EQ(ok_body(post(cli, project_path("p", "/prioritize"), ask), 200).at("order"), before) << daemon.log();
  EXPECT_NE(daemon.log().find("project model rebuilt from stored results"), std::string::npos) << daemon.log();
}

TEST(ChangedFilesDaemonViews, ATestsReportedFileIsShownInTheTestViews) {
  Daemon daemon;
  auto cli = daemon.client();
  ok_body(post(cli, project_path("p", "/cycles"),
               {{"cycle", "c1"},
                {"results",
                 {{{"test", "AlphaTest.one"}, {"verdict", "passed"}, {"duration", 1}, {"file", "tests/alpha_test.py"}},
                  {{"test", "BetaTest.two"}, {"verdict", "passed"}, {"duration", 1}}}}}),
          201);
  const json detail = get_body(cli, project_path("p", "/tests/AlphaTest.one"));
  EXPECT_EQ(detail.at("file"), "tests/alpha_test.py");
  EXPECT_FALSE(get_body(cli, project_path("p", "/tests/BetaTest.two")).contains("file"));
  const json list = get_body(cli, project_path("p", "/tests"));
  ASSERT_EQ(list.at("tests").size(), 2u);
  EXPECT_EQ(list.at("tests").at(0).at("file"), "tests/alpha_test.py");
  EXPECT_FALSE(list.at("tests").at(1).contains("file"));
}

// A never-failed test whose own file changed is run before the tests that never failed, once the
// project has seen changes break the tests they touched. Measured in the core: three cycles in which a
// test failed for the first time when its own module changed are enough (with two, it is not); the
// scenario gives four. The tests report their files (`file`), the changes name the source modules,
// which share the tests' stems (src/module7.py ~ tests/module7_test.py).
TEST(ChangedFilesDaemonEvidence, ATestWhoseOwnFileChangedComesAheadOfTestsThatNeverFailed) {
  Daemon daemon;
  auto cli = daemon.client();
  std::vector<std::string> tests;
  json results = json::array();
  for (int i = 0; i < 30; ++i) {
    tests.push_back(cat(cat("Module", std::to_string(i)), "Test.test_it"));
    results.push_back({{"test", tests.back()},
                       {"verdict", "passed"},
                       {"duration", 1.0},
                       {"file", cat(cat("tests/module", std::to_string(i)), "_test.py")}});
  }
  const auto module_source = [](int i) { return cat(cat("src/module", std::to_string(i)), ".py"); };
  int cycle = 0;
  const auto post_cycle = [&](json r, json changes) {
    json body = {{"cycle", cat("c", std::to_string(++cycle))}, {"results", std::move(r)}};
    if (!changes.empty()) body["changed_files"] = std::move(changes);
    ok_body(post(cli, project_path("p", "/cycles"), body), 201);
  };
  for (int k = 0; k < 3; ++k) post_cycle(results, json::array());  // history: every test passes
  for (int k = 0; k < 4; ++k) {  // evidence: module k's change breaks module k's test, its first failure
    json r = results;
    r[static_cast<std::size_t>(k)]["verdict"] = "failed";
    post_cycle(std::move(r), json::array({module_source(k)}));
  }
  for (const int probe : {20, 25, 29}) {  // never failed
    const json order =
        ok_body(post(cli, project_path("p", "/prioritize"), {{"tests", tests}, {"changed_files", {module_source(probe)}}}), 200);
    const auto names = order.at("order").get<std::vector<std::string>>();
    const auto at = std::find(names.begin(), names.end(), tests[static_cast<std::size_t>(probe)]) - names.begin();
    // Ahead of every other never-failed test (modules 4..29).
    for (std::size_t q = 0; q < static_cast<std::size_t>(at); ++q) {
      const auto index = std::find(tests.begin(), tests.end(), names[q]) - tests.begin();
      EXPECT_LT(index, 4) << names[q] << " (never failed) ran before " << tests[static_cast<std::size_t>(probe)];
    }
    // And without the change it has no such place.
    const json plain = ok_body(post(cli, project_path("p", "/prioritize"), {{"tests", tests}}), 200);
    const auto plain_names = plain.at("order").get<std::vector<std::string>>();
    EXPECT_GT(std::find(plain_names.begin(), plain_names.end(), tests[static_cast<std::size_t>(probe)]) - plain_names.begin(),
              at);
  }
}

}  // namespace
