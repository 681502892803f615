// `qprio prioritize` and `qprio record` with --changed-files and --changed-since, as a CI job runs them
// in a real git checkout against a real qpriod: the CLI sends git's changed files as changed_files and so
// gets the order the API gives for those files; record sends each result's repository-relative file.
// A stand-in server that keeps the request bodies checks exactly what was sent, beside (never instead
// of) the real daemon. git failing is one warning and the order without changes, --strict or not.
#include <gtest/gtest.h>
#include <httplib.h>

#include <cctype>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/support/cli_run.h"
#include "tests/support/daemon.h"
#include "tests/support/git_checkout.h"
#include "tests/support/temp_dir.h"
#include "tests/support/text.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using qprio::testing::CliRun;
using qprio::testing::TempDir;
using Lines = std::vector<std::string>;

Lines lines_of(const std::string& text) {
  Lines out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) out.push_back(line);
  return out;
}

// Tests and their source files: cart's tests live in tests/cart_test.cc, and so on.
const Lines kTests = {"CartTest.Adds", "CartTest.Removes", "PriceTest.Rounds", "TaxTest.Rates", "ShipTest.Zones"};
std::string file_of(const std::string& test) {
  std::string stem = test.substr(0, test.find("Test."));
  for (char& c : stem) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return "tests/" + stem + "_test.cc";
}
std::string test_list() {
  std::string text;
  for (const std::string& t : kTests) text += t + "\n";
  return text;
}

// The checkout: main holds every file; the branch changed the cart code and its test (and a doc).
const Lines kBranchChange = {"docs/cart.md", "src/cart.cc", "tests/cart_test.cc"};
void make_checkout(const fs::path& dir) {
  for (const char* f : {"src/cart.cc", "src/price.cc", "src/tax.cc", "src/ship.cc", "tests/cart_test.cc",
                        "tests/price_test.cc", "tests/tax_test.cc", "tests/ship_test.cc"}) {
    fs::create_directories((dir / f).parent_path());
    std::ofstream(dir / f) << "// " << f << "\n";
  }
  qprio::testing::commit_all_as_main(dir);
  qprio::testing::commit_file(dir, "src/cart.cc", "// changed\n");
  qprio::testing::commit_file(dir, "tests/cart_test.cc", "// changed too\n");
  qprio::testing::commit_file(dir, "docs/cart.md", "cart\n");
}

json post(const qprio::testing::Daemon& daemon, const std::string& path, const json& body) {
  auto client = daemon.client();
  const auto res = client.Post(path, body.dump(), "application/json");
  if (!res) throw std::runtime_error("no answer for " + path);
  if (res->status != 200 && res->status != 201)
    throw std::runtime_error(path + " -> " + std::to_string(res->status) + " " + res->body);
  return json::parse(res->body);
}

// History in which the cart tests failed whenever the cart code changed, and the price test failed
// last (so without a change the price test goes first).
void record_history(const qprio::testing::Daemon& daemon) {
  for (int cycle = 1; cycle <= 6; ++cycle) {
    const bool cart_change = cycle % 2 == 1;
    json results = json::array();
    for (const std::string& t : kTests) {
      const bool failed = (cart_change && t.starts_with("Cart")) || (cycle == 6 && t.starts_with("Price"));
      results.push_back({{"test", t}, {"verdict", failed ? "failed" : "passed"}, {"duration", 1.0}, {"file", file_of(t)}});
    }
    json body = {{"cycle", "h" + std::to_string(cycle)}, {"results", results}};
    body["changed_files"] = cart_change ? Lines{"src/cart.cc"} : Lines{"src/tax.cc"};
    post(daemon, "/api/v1/projects/shop/cycles", body);
  }
}

Lines api_order(const qprio::testing::Daemon& daemon, const std::optional<Lines>& changed) {
  json body = {{"tests", kTests}};
  if (changed) body["changed_files"] = *changed;
  return post(daemon, "/api/v1/projects/shop/prioritize", body)["order"].get<Lines>();
}

// Answers prioritize with the tests in the order given and records every body it gets.
class KeepingServer {
 public:
  KeepingServer() {
    server_.Post(".*", [this](const httplib::Request& req, httplib::Response& res) {
      std::lock_guard lock(mutex_);
      const json body = json::parse(req.body);
      bodies_.push_back(body);
      if (req.path.ends_with("/prioritize"))
        res.set_content(json({{"order", body["tests"]}, {"model_version", 1}, {"unknown_tests", 0}}).dump(),
                        "application/json");
      else
        res.set_content(json({{"tests", 1}, {"failures", 0}, {"model_version", 1}}).dump(), "application/json");
      res.status = req.path.ends_with("/cycles") ? 201 : 200;
    });
    port_ = server_.bind_to_any_port("127.0.0.1");
    thread_ = std::thread([this] { server_.listen_after_bind(); });
    while (!server_.is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ~KeepingServer() {
    server_.stop();
    thread_.join();
  }
  std::string url() const { return "http://127.0.0.1:" + std::to_string(port_); }
  std::vector<json> bodies() {
    std::lock_guard lock(mutex_);
    return bodies_;
  }

 private:
  httplib::Server server_;
  std::thread thread_;
  std::mutex mutex_;
  std::vector<json> bodies_;
  int port_ = 0;
};

TEST(ChangedSince, PrioritizeInACheckoutGetsTheOrderTheApiGivesForGitsChangedFiles) {
  TempDir checkout;
  make_checkout(checkout.path());
  ASSERT_FALSE(::testing::Test::HasFatalFailure());
  qprio::testing::Daemon daemon;
  ASSERT_NO_THROW(record_history(daemon));
  const Lines expected = api_order(daemon, kBranchChange);
  // From a subdirectory too: git names the files from the top level.
  for (const fs::path& cwd : {checkout.path(), checkout.path() / "src"}) {
    const CliRun run = qprio::testing::run_qprio(
        {"prioritize", "--server", daemon.base_url(), "--project", "shop", "--tests-from", "-", "--changed-since",
         "main"},
        test_list(), {}, cwd);
    EXPECT_EQ(run.exit_code, 0) << run.err;
    EXPECT_EQ(run.err, "") << "no warning when git answers";
    EXPECT_EQ(lines_of(run.out), expected) << cwd;
  }
  // Without a --tests-from list (every test the project saw) the change still reaches the ranking.
  const CliRun known = qprio::testing::run_qprio(
      {"prioritize", "--server", daemon.base_url(), "--project", "shop", "--changed-since", "main"}, {}, {},
      checkout.path());
  EXPECT_EQ(known.exit_code, 0) << known.err;
  const Lines all = lines_of(known.out);
  EXPECT_EQ(std::set<std::string>(all.begin(), all.end()), std::set<std::string>(kTests.begin(), kTests.end()));
  // The same list through --changed-files (CRLF, blank lines) gives the same order.
  std::ofstream(checkout.file("changes.txt")) << "docs/cart.md\r\n\r\nsrc/cart.cc\r\ntests/cart_test.cc\r\n";
  const CliRun listed = qprio::testing::run_qprio(
      {"prioritize", "--server", daemon.base_url(), "--project", "shop", "--tests-from", "-", "--changed-files",
       checkout.file("changes.txt").string()},
      test_list(), {}, checkout.path());
  EXPECT_EQ(listed.exit_code, 0) << listed.err;
  EXPECT_EQ(lines_of(listed.out), expected);
}

TEST(ChangedSince, SendsGitsFilesAsChangedFilesAndNothingWithoutTheOption) {
  TempDir checkout;
  make_checkout(checkout.path());
  ASSERT_FALSE(::testing::Test::HasFatalFailure());
  KeepingServer server;
  const CliRun with = qprio::testing::run_qprio(
      {"prioritize", "--server", server.url(), "--project", "shop", "--cycle", "c1", "--tests-from", "-",
       "--changed-since", "main"},
      test_list(), {}, checkout.path());
  EXPECT_EQ(with.exit_code, 0) << with.err;
  const CliRun without = qprio::testing::run_qprio(
      {"prioritize", "--server", server.url(), "--project", "shop", "--tests-from", "-"}, test_list(), {},
      checkout.path());
  EXPECT_EQ(without.exit_code, 0) << without.err;
  const std::vector<json> bodies = server.bodies();
  ASSERT_EQ(bodies.size(), 2u);
  EXPECT_EQ(bodies[0]["changed_files"], json(kBranchChange)) << bodies[0].dump();
  EXPECT_EQ(bodies[0]["cycle"], "c1");
  EXPECT_FALSE(bodies[1].contains("changed_files")) << bodies[1].dump();
}

TEST(ChangedSince, GitFailingIsOneWarningAndTheOrderWithoutChangesAlsoUnderStrict) {
  TempDir not_a_checkout;
  qprio::testing::Daemon daemon;
  ASSERT_NO_THROW(record_history(daemon));
  const Lines expected = api_order(daemon, std::nullopt);
  for (const bool strict : {false, true}) {
    std::vector<std::string> args = {"prioritize", "--server", daemon.base_url(), "--project", "shop",
                                     "--tests-from", "-", "--changed-since", "main"};
    if (strict) args.push_back("--strict");
    const CliRun run = qprio::testing::run_qprio(args, test_list(), {}, not_a_checkout.path());
    EXPECT_EQ(run.exit_code, 0) << run.err;
    EXPECT_EQ(lines_of(run.out), expected);
    EXPECT_EQ(lines_of(run.err).size(), 1u) << run.err;
    EXPECT_EQ(qprio::testing::count_lines_with(run.err, "qprio: warning: git diff --name-only main...HEAD"), 1u)
        << run.err;
    EXPECT_NE(run.err.find("going on without changed files"), std::string::npos) << run.err;
  }
}

TEST(ChangedSince, AShallowCloneWithoutTheBaseWarnsOnceAndStillPrintsAnOrder) {
  TempDir origin, work;
  make_checkout(origin.path());
  ASSERT_FALSE(::testing::Test::HasFatalFailure());
  qprio::testing::git(work.path(),
                      {"clone", "-q", "--depth", "1", "--branch", "feature", "file://" + origin.path().string(), "c"});
  ASSERT_FALSE(::testing::Test::HasFatalFailure());
  qprio::testing::Daemon daemon;
  ASSERT_NO_THROW(record_history(daemon));
  const CliRun run = qprio::testing::run_qprio(
      {"prioritize", "--server", daemon.base_url(), "--project", "shop", "--tests-from", "-", "--changed-since",
       "origin/main", "--strict"},
      test_list(), {}, work.path() / "c");
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(lines_of(run.out), api_order(daemon, std::nullopt));
  EXPECT_EQ(lines_of(run.err).size(), 1u) << run.err;
  EXPECT_NE(run.err.find("shallow clone"), std::string::npos) << run.err;
}

TEST(ChangedSince, RecordSendsEachResultsRepositoryRelativeFileAndTheChange) {
  TempDir checkout;
  make_checkout(checkout.path());
  ASSERT_FALSE(::testing::Test::HasFatalFailure());
  fs::create_directories(checkout.path() / "build");
  // GoogleTest under CMake writes the absolute source path; pytest a relative one; an outside path is dropped.
  const std::string top = fs::canonical(checkout.path()).string();
  std::ofstream(checkout.path() / "build" / "report.xml")
      << "<testsuites><testsuite name=\"CartTest\">"
         "<testcase classname=\"CartTest\" name=\"Adds\" file=\"" << top << "/tests/cart_test.cc\" time=\"0.1\"/>"
         "<testcase classname=\"CartTest\" name=\"Removes\" file=\"" << top << "/build/../tests/cart_test.cc\" time=\"0.1\">"
         "<failure message=\"x\"/></testcase>"
         "<testcase classname=\"PriceTest\" name=\"Rounds\" file=\"tests/price_test.cc\" time=\"0.1\"/>"
         "<testcase classname=\"TaxTest\" name=\"Rates\" file=\"/usr/src/gtest/gtest-all.cc\" time=\"0.1\"/>"
         "</testsuite></testsuites>";
  KeepingServer server;
  const CliRun run = qprio::testing::run_qprio(
      {"record", "--server", server.url(), "--project", "shop", "--cycle", "r1", "--changed-since", "main",
       "report.xml"},
      {}, {}, checkout.path() / "build");
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(run.err, "");
  const std::vector<json> bodies = server.bodies();
  ASSERT_EQ(bodies.size(), 1u);
  EXPECT_EQ(bodies[0]["changed_files"], json(kBranchChange)) << bodies[0].dump();
  std::map<std::string, std::string> files;
  for (const json& r : bodies[0]["results"]) files[r["test"].get<std::string>()] = r.value("file", "");
  EXPECT_EQ(files, (std::map<std::string, std::string>{{"CartTest.Adds", "tests/cart_test.cc"},
                                                       {"CartTest.Removes", "tests/cart_test.cc"},
                                                       {"PriceTest.Rounds", "tests/price_test.cc"},
                                                       {"TaxTest.Rates", ""}}));

  // The real daemon takes the same cycle.
  qprio::testing::Daemon daemon;
  const CliRun real = qprio::testing::run_qprio(
      {"record", "--strict", "--server", daemon.base_url(), "--project", "shop", "--cycle", "r1", "--changed-since",
       "main", "report.xml"},
      {}, {}, checkout.path() / "build");
  EXPECT_EQ(real.exit_code, 0) << real.err;
  EXPECT_NE(real.out.find("qprio: recorded 4 tests (1 failures) for cycle r1"), std::string::npos) << real.out;
}

}  // namespace
