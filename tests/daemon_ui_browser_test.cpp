// The dashboard in a real headless Chromium (Debian's chromium, driven by playwright-core from npm, installed
// into a cache under the build tree; no browser download) against a real qpriod with cycles posted through
// the API: every page loads with no console error and no failed request; the APFDc chart has one point per
// evaluated cycle; the detection curve ends at (1, 1); the next-order table is GET prioritize's order; a test
// named like an HTML tag renders as text; with a token the pages go through the login page; a narrow window
// does not scroll sideways; each cycle's changed-file count and the orders its change moved are drawn, and
// the next order's change reasons shown. Also takes the README's screenshots (iofrol.csv replayed cycle by
// cycle) and measures the page load of a 1,000-cycle x 2,000-test project (reported, never asserted on time).
// Missing chromium, node or an npm install that fails fails these tests: they never skip.
// ctest-label: slow (a browser, the iofrol replay through the API and a 1,000-cycle project)

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/replay/dataset.h"
#include "core/rl/rng.h"
#include "tests/support/daemon.h"
#include "tests/support/paths.h"
#include "tests/support/run_command.h"
#include "tests/support/runner_env.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using qprio::testing::CommandRun;
using qprio::testing::Daemon;
using qprio::testing::DaemonOptions;

const std::string kXss = "<img src=x onerror=alert(1)>";
constexpr const char* kChromium = "/usr/bin/chromium";

// node_modules with playwright-core, installed once per build tree (flock: ctest -j may start several).
fs::path playwright_modules(std::string& why) {
  const fs::path cache = qprio::testing::executable_dir() / "playwright-cache";
  fs::create_directories(cache);
  const fs::path modules = cache / "node_modules";
  if (fs::exists(modules / "playwright-core" / "package.json")) return modules;
  const std::string script =
      "cd " + qprio::testing::shell_quote(cache.string()) +
      " && { test -f package.json || echo '{\"name\":\"qprio-playwright-cache\",\"version\":\"1.0.0\",\"private\":true}' > package.json; }"
      " && { test -f node_modules/playwright-core/package.json"
      " || npm install --no-audit --no-fund --loglevel=error playwright-core@1; }";
  const CommandRun install = qprio::testing::run_command({"flock", (cache / ".lock").string(), "sh", "-c", script}, {},
                                                         {}, std::chrono::seconds(600));
  if (install.exit_code != 0 || !fs::exists(modules / "playwright-core" / "package.json")) {
    why = "npm install playwright-core@1 failed (exit " + std::to_string(install.exit_code) + "): " + install.out + install.err;
    return {};
  }
  return modules;
}

fs::path screenshot_dir() {
  const fs::path dir = qprio::testing::executable_dir() / "dashboard-screenshots";
  fs::create_directories(dir);
  return dir;
}

void post(httplib::Client& cli, const std::string& path, const json& body, int status) {
  const auto res = cli.Post(path, body.dump(), "application/json");
  ASSERT_TRUE(res) << path;
  ASSERT_EQ(res->status, status) << path << ": " << res->body;
}

// Replays iofrol.csv through the API as a CI job would: ask for the order of the cycle's tests (served for its
// id), then post its verdicts.
void replay_iofrol(httplib::Client& cli, const std::string& project) {
  const auto data = qprio::replay::read_dataset(qprio::testing::shared_file("data/tp_rl/iofrol.csv"),
                                                qprio::replay::Format::automatic);
  for (const auto& cycle : data.cycles) {
    json tests = json::array(), results = json::array();
    for (const auto& r : cycle.results) {
      tests.push_back(r.test);
      results.push_back({{"test", r.test}, {"verdict", std::string(qprio::tcp::to_string(r.verdict))}, {"duration", r.duration}});
    }
    const std::string id = "iofrol-" + cycle.id;
    post(cli, "/api/v1/projects/" + project + "/prioritize", {{"tests", tests}, {"cycle", id}}, 200);
    post(cli, "/api/v1/projects/" + project + "/cycles", {{"cycle", id}, {"results", results}}, 201);
  }
}

json run_browser(const Daemon& daemon, const json& visits) {
  std::string why;
  const fs::path modules = playwright_modules(why);
  if (modules.empty()) throw std::runtime_error(why);
  const json cfg = {{"base", daemon.base_url()}, {"chromium", kChromium}, {"modules", modules.string()}, {"visits", visits}};
  const fs::path script = fs::path(QPRIO_SOURCE_DIR) / "tests" / "browser" / "dashboard_check.js";
  const CommandRun run = qprio::testing::run_command({"node", script.string(), cfg.dump()}, {}, {}, std::chrono::seconds(600));
  if (run.exit_code != 0) throw std::runtime_error("browser script failed (exit " + std::to_string(run.exit_code) + "): " + run.err);
  return json::parse(run.out);
}

void expect_clean(const json& visit, const std::string& name) {
  EXPECT_FALSE(visit.contains("timeout")) << name << ": " << visit.value("timeout", "") << "\n" << visit["body_text"];
  EXPECT_EQ(visit["problems"]["console_errors"], json::array()) << name;
  EXPECT_EQ(visit["problems"]["failed_requests"], json::array()) << name;
  EXPECT_EQ(visit["problems"]["http_errors"], json::array()) << name;
  EXPECT_EQ(visit["errors_shown"], json::array()) << name;
}

class DashboardBrowser : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(fs::exists(kChromium)) << "chromium is missing: install it (deploy/install-deps.sh)";
    ASSERT_EQ(qprio::testing::run_command({"node", "--version"}).exit_code, 0) << "node is missing (deploy/install-deps.sh)";
  }
};

TEST_F(DashboardBrowser, IofrolReplayPagesLoadCleanChartEveryCycleAndRenderNamesAsText) {
  Daemon daemon;
  auto cli = daemon.client();
  cli.set_read_timeout(60, 0);
  replay_iofrol(cli, "iofrol");
  for (int c = 1; c <= 3; ++c) {
    post(cli, "/api/v1/projects/xss/cycles",
         {{"cycle", std::string("x").append(std::to_string(c))},
          {"results", json::array({{{"test", kXss}, {"verdict", c == 2 ? "passed" : "failed"}, {"duration", 1.5}},
                                   {{"test", "plain"}, {"verdict", "passed"}, {"duration", 0.5}}})}},
         201);
  }
  const fs::path shots = screenshot_dir();
  const json visits = json::array({
      {{"name", "projects"}, {"path", "/"}, {"screenshot", (shots / "dashboard-projects.png").string()}},
      {{"name", "project"}, {"path", "/ui/projects/iofrol"}, {"screenshot", (shots / "dashboard-project.png").string()},
       {"sort_tests_by", "test"}},
      {{"name", "narrow"}, {"path", "/ui/projects/iofrol"}, {"width", 900}, {"height", 800}, {"dark", true},
       {"screenshot", (shots / "dashboard-project-dark-900.png").string()}},
      {{"name", "xss"}, {"path", "/ui/projects/xss"}},
      {{"name", "taxi"}, {"path", "/ui/taxi"}, {"screenshot", (shots / "dashboard-taxi.png").string()}},
      {{"name", "unknown"}, {"path", "/ui/projects/nope"}, {"expect_error", true}},
  });
  const json seen = run_browser(daemon, visits)["visits"];

  for (const char* name : {"projects", "project", "narrow", "xss", "taxi"}) expect_clean(seen[name], name);
  EXPECT_NE(seen["projects"]["url"].get<std::string>().find("/ui/"), std::string::npos) << "/ redirects to /ui/";
  EXPECT_NE(seen["projects"]["body_text"].get<std::string>().find("iofrol"), std::string::npos);

  // One APFDc point per evaluated cycle (null where a cycle had no failure), one rolling mean per cycle.
  const json series = qprio::testing::get_json(daemon, "/api/v1/projects/iofrol/series?limit=1000")["cycles"];
  ASSERT_EQ(series.size(), 320u);
  std::size_t failing = 0;
  for (const auto& row : series) failing += row["failures"].get<int>() > 0 ? 1 : 0;
  const json& quality = seen["project"]["charts"]["quality-chart"];
  ASSERT_EQ(quality.size(), 5u) << quality.dump();
  EXPECT_EQ(quality[0]["points"], series.size());
  EXPECT_EQ(quality[0]["non_null"], failing);
  EXPECT_EQ(quality[1]["non_null"], failing) << "the baseline is scored on the same cycles";
  EXPECT_EQ(quality[4]["points"], series.size() - failing) << "the cycles without failures are marked";
  EXPECT_NE(seen["project"]["change_hint"].get<std::string>().find("No cycle here carried changed files"), std::string::npos)
      << "iofrol posts no changed files: no change series, and the page says so; " << seen["project"]["change_hint"];

  // The detection curve ends at (1, 1) for every order.
  const json& detection = seen["project"]["charts"]["detection-chart"];
  ASSERT_EQ(detection.size(), 3u);
  for (const auto& d : detection) {
    EXPECT_DOUBLE_EQ(d["last"]["x"].get<double>(), 1.0) << d["label"];
    EXPECT_DOUBLE_EQ(d["last"]["y"].get<double>(), 1.0) << d["label"];
  }
  EXPECT_EQ(seen["project"]["charts"]["first-failure-chart"][0]["points"], failing);

  // The next-order table is GET prioritize's order.
  const json order = qprio::testing::get_json(daemon, "/api/v1/projects/iofrol/prioritize?limit=50")["order"];
  EXPECT_EQ(seen["project"]["next_tests"], order);
  const json tests = qprio::testing::get_json(daemon, "/api/v1/projects/iofrol/tests?limit=10000");
  EXPECT_EQ(seen["project"]["tests_rows"], tests["total"]);
  EXPECT_FALSE(seen["project"]["tests_first_after_sort"].get<std::string>().empty());

  EXPECT_LE(seen["narrow"]["scroll_width"].get<int>(), 900) << "no sideways scrolling at 900 px";

  // The test named like an HTML tag is text: shown verbatim, no <img> created, no alert.
  const std::string xss_text = seen["xss"]["body_text"];
  EXPECT_NE(xss_text.find(kXss), std::string::npos) << xss_text;
  EXPECT_EQ(seen["xss"]["img_elements"], 0);
  EXPECT_EQ(seen["xss"]["next_tests"][0], kXss);

  const json& curve = seen["taxi"]["charts"]["curve-chart"];
  ASSERT_EQ(curve.size(), 3u);
  EXPECT_GT(curve[0]["points"].get<int>(), 10);
  EXPECT_NE(curve[1]["label"].get<std::string>().find("13.07"), std::string::npos) << curve[1]["label"];

  // An unknown project says so in the page instead of drawing empty charts.
  const json& unknown = seen["unknown"];
  ASSERT_FALSE(unknown["errors_shown"].empty());
  EXPECT_NE(unknown["errors_shown"][0].get<std::string>().find("no project named 'nope'"), std::string::npos)
      << unknown["errors_shown"].dump();
  EXPECT_EQ(unknown["problems"]["failed_requests"], json::array());
  std::cout << "dashboard screenshots in " << shots << "\n";
}

// Changed files through the real API: six cycles, four of them with changed_files (one of them a test's own
// file, another a directory named like an HTML tag), then a pending prioritize call with a change. The quality
// chart has a changed-file bar per cycle that carried changes, at the count posted, and a triangle on every
// cycle the series says the change moved the order of (at least one here: the file that broke a test twice
// changed again); each bar's tooltip gives the count and whether the order moved; the line under the chart
// counts them; the next order shows the daemon's change reasons as text. Answered as a daemon from before
// changed files would (fields stripped from the JSON), the page loads clean and draws no change series.
TEST_F(DashboardBrowser, ChangedFilesPerCycleAndTheOrdersTheyMovedAreShown) {
  Daemon daemon;
  auto cli = daemon.client();
  const std::string widget = "<i>src</i>/widget.c";
  const std::vector<std::string> tests = {"tests/test_alpha.py::test_a", "tests/test_beta.py::test_b",
                                          "tests/test_gamma.py::test_c", "tests/test_delta.py::test_d"};
  struct Cycle {
    std::vector<std::string> changed;
    std::string failing;
  };
  const std::vector<Cycle> cycles = {{{}, tests[0]},
                                     {{widget}, tests[2]},
                                     {{"docs/readme.md"}, tests[0]},
                                     {{widget}, tests[2]},
                                     {{}, tests[0]},
                                     {{widget, "tests/test_delta.py"}, tests[0]}};
  for (std::size_t c = 0; c < cycles.size(); ++c) {
    const std::string id = "ch" + std::to_string(c + 1);
    json results = json::array();
    for (const auto& t : tests) {
      results.push_back({{"test", t}, {"verdict", t == cycles[c].failing ? "failed" : "passed"}, {"duration", 1.0}});
    }
    json body = {{"cycle", id}, {"results", results}};
    if (!cycles[c].changed.empty()) body["changed_files"] = cycles[c].changed;
    post(cli, "/api/v1/projects/changes/cycles", body, 201);
  }
  post(cli, "/api/v1/projects/changes/prioritize",
       {{"tests", tests}, {"cycle", "ch7"}, {"changed_files", json::array({widget, "tests/test_delta.py"})}}, 200);

  // What the daemon says: the page must show exactly this.
  const json series = qprio::testing::get_json(daemon, "/api/v1/projects/changes/series")["cycles"];
  ASSERT_EQ(series.size(), cycles.size());
  json bars = json::array(), moved = json::array();
  for (std::size_t c = 0; c < series.size(); ++c) {
    const json& row = series[c];
    ASSERT_TRUE(row.contains("changed_files") && row.contains("change_moved_order"))
        << "the daemon's series has no changed_files / change_moved_order yet (server half of issue 21): " << row.dump();
    EXPECT_EQ(row["changed_files"], cycles[c].changed.size()) << row.dump();
    if (row["changed_files"].get<int>() > 0) bars.push_back({row["seq"], row["changed_files"]});
    if (row["change_moved_order"] == true) moved.push_back({row["seq"], row["changed_files"]});
  }
  ASSERT_FALSE(moved.empty()) << "no cycle's change moved its order, so there is no marker to check: " << series.dump();

  const json visits = json::array({
      {{"name", "changes"}, {"path", "/ui/projects/changes"},
       {"screenshot", (screenshot_dir() / "dashboard-project-changes.png").string()},
       {"tooltips", {{"chart", "quality-chart"}, {"label", "files changed (right axis)"}}}},
      {{"name", "old"}, {"path", "/ui/projects/changes"},
       {"strip_fields", {{"/series", {"changed_files", "change_moved_order"}}, {"/next", {"reasons"}}}}},
  });
  const json seen = run_browser(daemon, visits)["visits"];
  const json& page = seen["changes"];
  expect_clean(page, "changes");
  const json& quality = page["charts"]["quality-chart"];
  ASSERT_EQ(quality.size(), 7u) << quality.dump();
  EXPECT_EQ(quality[5]["label"], "files changed (right axis)");
  EXPECT_EQ(quality[5]["values"], bars) << "one bar per cycle with changed files, at its count";
  EXPECT_EQ(quality[6]["label"], "the change moved the order");
  EXPECT_EQ(quality[6]["values"], moved) << "a marker on every cycle whose order the change moved, and only there";

  // Each bar's tooltip: the cycle, its count, whether the order moved.
  ASSERT_TRUE(page["tooltips"].is_array()) << page["tooltips"];
  ASSERT_EQ(page["tooltips"].size(), bars.size());
  for (std::size_t k = 0; k < bars.size(); ++k) {
    const json& tip = page["tooltips"][k];
    const int seq = bars[k][0], files = bars[k][1];
    const bool was_moved = std::find(moved.begin(), moved.end(), bars[k]) != moved.end();
    EXPECT_EQ(tip["title"], json::array({"cycle ch" + std::to_string(seq)})) << tip;
    EXPECT_EQ(tip["lines"], json::array({"files changed: " + std::to_string(files)})) << tip;
    EXPECT_EQ(tip["footer"], json::array({std::to_string(files) + (files == 1 ? " file" : " files") + " changed",
                                          was_moved ? "the change moved the order" : "the change left the order as it was"}))
        << tip;
  }
  const std::string hint = page["change_hint"];
  EXPECT_NE(hint.find(std::to_string(bars.size()) + " of " + std::to_string(series.size()) + " cycles carried changed files; "
                      "the change moved the order in " + std::to_string(moved.size()) + "."),
            std::string::npos)
      << hint;

  // The next order: the daemon's reasons, verbatim and as text (the key "<i>src</" stays text).
  const json next = qprio::testing::get_json(daemon, "/api/v1/projects/changes/next");
  json reasons = json::array();
  for (const auto& t : next["order"]) reasons.push_back(t.value("reasons", json::array()));
  EXPECT_EQ(page["next_reasons"], reasons);
  const std::string all_reasons = page["next_reasons"].dump();
  EXPECT_NE(all_reasons.find("its file changed"), std::string::npos) << all_reasons;
  EXPECT_NE(all_reasons.find("failed 2 of the 3 times <i>src</"), std::string::npos) << all_reasons;
  EXPECT_NE(page["next_hint"].get<std::string>().find("Ranked with the 2 files the pending cycle ch7 changed."), std::string::npos)
      << page["next_hint"];

  // An older daemon: no change fields, no change series, no error.
  const json& old = seen["old"];
  expect_clean(old, "old");
  EXPECT_EQ(old["charts"]["quality-chart"].size(), 5u) << old["charts"]["quality-chart"].dump();
  EXPECT_NE(old["change_hint"].get<std::string>().find("No cycle here carried changed files"), std::string::npos) << old["change_hint"];
  for (const auto& r : old["next_reasons"]) EXPECT_EQ(r, json::array());
}

TEST_F(DashboardBrowser, WithATokenPagesGoThroughTheLoginPageAndTheCookieOpensReadsOnly) {
  const std::string token = "browser-token-7";
  Daemon daemon(DaemonOptions::with_env({{"QPRIO_TOKEN", token}}));
  auto cli = daemon.client(token);
  for (int c = 1; c <= 3; ++c) {
    post(cli, "/api/v1/projects/web/cycles",
         {{"cycle", std::string("w").append(std::to_string(c))},
          {"results", json::array({{{"test", "a"}, {"verdict", c == 2 ? "failed" : "passed"}, {"duration", 1.0}},
                                   {{"test", "b"}, {"verdict", "passed"}, {"duration", 2.0}}})}},
         201);
  }
  const json visits = json::array({
      {{"name", "login"}, {"path", "/ui/projects/web"}, {"login_token", token}, {"wrong_token_first", true},
       {"api_get", "/api/v1/projects/web/series"}, {"api_post", "/api/v1/projects/web/prioritize"}},
  });
  const json seen = run_browser(daemon, visits)["visits"]["login"];
  EXPECT_NE(seen["login_url"].get<std::string>().find("/ui/login?next="), std::string::npos) << seen["login_url"];
  EXPECT_NE(seen["wrong_token_url"].get<std::string>().find("error=1"), std::string::npos);
  EXPECT_NE(seen["wrong_token_message"].get<std::string>().find("not the one"), std::string::npos);
  EXPECT_EQ(seen["url"], daemon.base_url() + "/ui/projects/web") << "back where the login started";
  expect_clean(seen, "login");
  EXPECT_EQ(seen["api_get"], 200) << "the session cookie opens API reads";
  EXPECT_EQ(seen["api_post"], 401) << "but not writes";
}

// The cost figure: a project page with 1,000 cycles and 2,000 tests, every request done, measured in the
// browser. Printed (and recorded as a test property), not asserted: tests never assert on wall-clock time.
TEST_F(DashboardBrowser, ProjectPageOfAThousandCyclesAndTwoThousandTestsLoads) {
  Daemon daemon;
  auto cli = daemon.client();
  cli.set_read_timeout(60, 0);
  qprio::rl::Rng rng(20261215);
  constexpr int kTests = 2000, kCycles = 1000;
  std::vector<std::string> names;
  std::vector<double> base;
  for (int t = 0; t < kTests; ++t) {
    names.push_back(std::string("suite").append(std::to_string(t / 100)).append("::test_").append(std::to_string(t)));
    base.push_back(0.05 + 2.0 * rng.uniform());
  }
  for (int c = 1; c <= kCycles; ++c) {
    json results = json::array();
    for (int t = 0; t < kTests; ++t) {
      // 40 failure-prone tests fail now and then; the rest never do.
      const bool fails = t % 50 == 7 && rng.uniform() < 0.08;
      results.push_back({{"test", names[t]}, {"verdict", fails ? "failed" : "passed"}, {"duration", base[t] * (0.9 + 0.2 * rng.uniform())}});
    }
    post(cli, "/api/v1/projects/big/cycles", {{"cycle", std::string("b").append(std::to_string(c))}, {"results", results}}, 201);
  }
  const json visits = json::array({{{"name", "warm"}, {"path", "/ui/projects/big"}}, {{"name", "big"}, {"path", "/ui/projects/big"}}});
  const json seen = run_browser(daemon, visits)["visits"];
  expect_clean(seen["big"], "big");
  EXPECT_EQ(seen["big"]["charts"]["quality-chart"][0]["points"], kCycles);
  EXPECT_EQ(seen["big"]["tests_rows"], kTests);
  const double ms = seen["big"]["all_requests_done_ms"];
  RecordProperty("project_page_all_requests_done_ms", std::to_string(ms));
  std::cout << "project page, 1,000 cycles x 2,000 tests: all requests done after " << ms << " ms ("
            << seen["big"]["resources"] << " resources; until the page reported loaded and the network was idle: "
            << seen["big"]["load_ms"] << " ms; first visit " << seen["warm"]["all_requests_done_ms"] << " ms)\n";
}

}  // namespace
