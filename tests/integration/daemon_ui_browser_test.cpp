// The dashboard in a real headless Chromium (Debian's chromium, driven by playwright-core from npm, installed
// into a cache under the build tree; no browser download) against a real qpriod with cycles posted through
// the API: every page loads with no console error and no failed request; the APFDc chart has one point per
// evaluated cycle; the detection curve ends at (1, 1); the next-order table is GET prioritize's order; a test
// named like an HTML tag renders as text; with a token the pages go through the login page; a narrow window
// does not scroll sideways; each cycle's changed-file count and the orders its change moved are drawn, and
// the next order's change reasons shown; the per-cycle charts are labelled with cycle ids, the first-failure
// axis with round durations; the observation report (GET .../subsets) is drawn and tabled as the daemon
// answers it, with its empty states; a test's last failure reads the same, in runs, in both tables; counts
// are singular at 1; "Log out" shows only when the daemon has a login; sub-second durations print in ms. Also takes the README's screenshots (iofrol.csv replayed cycle by
// cycle) and measures the page load of a 1,000-cycle x 2,000-test project (reported, never asserted on time).
// Missing chromium, node or an npm install that fails fails these tests: they never skip.
// ctest-label: slow (a browser, the iofrol replay through the API and a 1,000-cycle project)

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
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

// The page's axis label for a cycle id (common.js shortId: 12 characters at most, an ellipsis past that).
std::string short_id(const std::string& id) { return id.size() > 12 ? id.substr(0, 11) + "\u2026" : id; }

// What fmtPct prints (JavaScript's toFixed(1) of a percentage, ties away from zero as the doubles here are).
std::string pct1(const json& x) {
  if (x.is_null()) return "\u2013";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f%%", std::floor(x.get<double>() * 1000.0 + 0.5) / 10.0);
  return buf;
}

// The round durations the first-failure axis may label, as common.js prints them.
bool is_round_duration_label(const std::string& label) {
  static const std::vector<std::string> round = {
      "1 ms", "2 ms", "5 ms", "10 ms", "20 ms", "50 ms", "100 ms", "200 ms", "500 ms", "1 s", "2 s", "5 s",
      "10 s", "30 s", "1 min", "2 min", "5 min", "10 min", "30 min", "1 h", "2 h", "6 h", "12 h", "1 d",
      "2 d", "7 d", "30 d", "100 d", "365 d", "3650 d", "36500 d", "365000 d"};
  return std::find(round.begin(), round.end(), label) != round.end();
}

// Every labelled tick of the x axis of `chart` is a cycle id of `series`; returns how many are labelled.
std::size_t expect_cycle_id_ticks(const json& axes, const std::string& chart, const json& series) {
  std::vector<std::string> ids;
  for (const auto& row : series) ids.push_back(short_id(row["cycle"].get<std::string>()));
  std::size_t labelled = 0;
  for (const auto& tick : axes[chart]["x"]) {
    const std::string label = tick["label"];
    if (label.empty()) continue;
    ++labelled;
    EXPECT_NE(std::find(ids.begin(), ids.end(), label), ids.end()) << chart << ": tick " << tick.dump() << " is no cycle id";
  }
  EXPECT_GE(labelled, 2u) << chart << ": " << axes[chart]["x"].dump();
  return labelled;
}

// The report's table and chart are the daemon's answer for the page's shares.
void expect_subsets_shown(const json& page, const json& answer) {
  const std::vector<double> table_shares = {0.1, 0.2, 0.3, 0.5};
  const json& rows = page["subsets_rows"];
  ASSERT_EQ(rows.size(), table_shares.size() + 3) << rows.dump();
  std::size_t k = 0;
  for (const auto& s : answer["shares"]) {
    const double share = s["share"];
    if (std::find_if(table_shares.begin(), table_shares.end(), [&](double t) { return std::abs(t - share) < 1e-9; }) ==
        table_shares.end()) {
      continue;
    }
    EXPECT_EQ(rows[k][0], std::to_string(static_cast<int>(std::lround(share * 100))) + "% of the time") << rows[k];
    EXPECT_EQ(rows[k][1], pct1(s["failing_cycles_caught"])) << rows[k];
    EXPECT_EQ(rows[k][2], pct1(s["failures_caught"])) << rows[k];
    ++k;
  }
  ASSERT_EQ(k, table_shares.size());
  json targets = json::array();
  for (const auto& c : answer["confidence"]) {
    const json& row = rows[k++];
    const std::string target = std::to_string(static_cast<int>(std::lround(c["confidence"].get<double>() * 100))) + "% target";
    if (c["share"].is_null()) {
      ASSERT_EQ(row.size(), 2u) << row;
      EXPECT_EQ(row[0], target);
      EXPECT_EQ(row[1], c.contains("reason") ? c["reason"] : answer["reason"]) << "the answer's reason, as it is";
    } else {
      EXPECT_EQ(row[0], target + ": " + pct1(c["share"]) + " of the time") << row;
      EXPECT_EQ(row[1], pct1(c["failing_cycles_caught"])) << row;
      targets.push_back({c["share"], c["failing_cycles_caught"]});
    }
  }
  const json& chart = page["charts"]["subsets-chart"];
  ASSERT_EQ(chart.size(), 3u) << chart.dump();
  json caught = json::array(), failures = json::array();
  for (const auto& s : answer["shares"]) {
    caught.push_back({s["share"], s["failing_cycles_caught"]});
    failures.push_back({s["share"], s["failures_caught"]});
  }
  EXPECT_EQ(chart[0]["values"], caught);
  EXPECT_EQ(chart[1]["values"], failures);
  EXPECT_EQ(chart[2]["label"], "confidence targets");
  EXPECT_EQ(chart[2]["values"], targets) << "each target marked at its share";
}

const std::string kSubsetsQuery = "/subsets?shares=0.05,0.1,0.2,0.3,0.4,0.5,0.6,0.7,0.8,0.9,1&cycles=50";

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
       {"sort_tests_by", "test"}, {"tooltips", {{"chart", "first-failure-chart"}, {"label", "qprio"}, {"limit", 5}}}},
      {{"name", "narrow"}, {"path", "/ui/projects/iofrol"}, {"width", 900}, {"height", 800}, {"dark", true},
       {"screenshot", (shots / "dashboard-project-dark-900.png").string()}},
      {{"name", "xss"}, {"path", "/ui/projects/xss"}},
      {{"name", "taxi"}, {"path", "/ui/taxi"}, {"screenshot", (shots / "dashboard-taxi.png").string()},
       {"formats", {{"fmtSeconds", {0.003, 0.0004, 0.25, 2.5, 0}}, {"fmtDuration", {0.005, 1, 30, 120, 3600, 86400}},
                    {"runsAgo", {0, 1, 2, nullptr}}}}},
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

  // The per-cycle charts: x ticks and tooltips name cycles by their ids; the first-failure axis ticks sit on
  // round durations printed compactly.
  const json& axes = seen["project"]["axes"];
  expect_cycle_id_ticks(axes, "quality-chart", series);
  expect_cycle_id_ticks(axes, "first-failure-chart", series);
  const json& first_ticks = axes["first-failure-chart"]["y"];
  EXPECT_GE(first_ticks.size(), 3u) << first_ticks.dump();
  for (const auto& tick : first_ticks) EXPECT_TRUE(is_round_duration_label(tick["label"])) << tick.dump();
  json failing_ids = json::array();
  for (const auto& row : series) {
    if (row["failures"].get<int>() > 0 && failing_ids.size() < 5) failing_ids.push_back("cycle " + row["cycle"].get<std::string>());
  }
  ASSERT_EQ(seen["project"]["tooltips"].size(), failing_ids.size()) << seen["project"]["tooltips"];
  for (std::size_t k = 0; k < failing_ids.size(); ++k) {
    EXPECT_EQ(seen["project"]["tooltips"][k]["title"], json::array({failing_ids[k]})) << seen["project"]["tooltips"][k];
  }

  // The observation report, as the daemon answers it for the page's shares.
  expect_subsets_shown(seen["project"], qprio::testing::get_json(daemon, "/api/v1/projects/iofrol" + kSubsetsQuery));

  // No token: nothing to log out of, so no link.
  EXPECT_EQ(seen["project"]["auth"], "none");
  EXPECT_FALSE(seen["project"]["logout_visible"]);
  EXPECT_FALSE(seen["taxi"]["logout_visible"]);

  // The test named like an HTML tag is text: shown verbatim, no <img> created, no alert.
  const std::string xss_text = seen["xss"]["body_text"];
  EXPECT_NE(xss_text.find(kXss), std::string::npos) << xss_text;
  EXPECT_EQ(seen["xss"]["img_elements"], 0);
  EXPECT_EQ(seen["xss"]["next_tests"][0], kXss);

  const json& curve = seen["taxi"]["charts"]["curve-chart"];
  ASSERT_EQ(curve.size(), 3u);
  EXPECT_GT(curve[0]["points"].get<int>(), 10);
  EXPECT_NE(curve[1]["label"].get<std::string>().find("13.07"), std::string::npos) << curve[1]["label"];
  // Sub-second training time in ms, never "0 s"; the formatters in the browser print what the pages show.
  std::string training;
  for (const auto& card : seen["taxi"]["cards"]) {
    if (card[0] == "Training") training = card[1];
  }
  EXPECT_NE(training, "0 s");
  EXPECT_TRUE(training.ends_with(" ms") || training.ends_with(" s")) << training;
  const json& formats = seen["taxi"]["formats"];
  EXPECT_EQ(formats["fmtSeconds"], json::array({"3 ms", "0.4 ms", "250 ms", "2.5 s", "0 s"})) << formats;
  EXPECT_EQ(formats["fmtDuration"], json::array({"5 ms", "1 s", "30 s", "2 min", "1 h", "1 d"})) << formats;
  EXPECT_EQ(formats["runsAgo"], json::array({"on its last run", "1 run ago", "2 runs ago", "never"})) << formats;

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

// A test that sat out two cycles after it failed: 4 cycles ago but 1 run ago. Both tables say "1 run ago"
// (the daemon's /next and /tests count the same runs), the detection hint and tags are singular at 1, and
// a project with a failing cycle too few for a confidence target shows the answer's reason; one without
// failing cycles shows the report's empty state.
TEST_F(DashboardBrowser, ALastFailureReadsTheSameInBothTablesAndCountsAreSingularAtOne) {
  Daemon daemon;
  auto cli = daemon.client();
  auto result = [](const char* test, const char* verdict) {
    return json{{"test", test}, {"verdict", verdict}, {"duration", 1.0}};
  };
  post(cli, "/api/v1/projects/units/cycles", {{"cycle", "u-1"}, {"results", {result("a", "failed"), result("b", "passed")}}}, 201);
  post(cli, "/api/v1/projects/units/cycles", {{"cycle", "u-2"}, {"results", {result("b", "passed")}}}, 201);
  post(cli, "/api/v1/projects/units/cycles", {{"cycle", "u-3"}, {"results", {result("b", "passed")}}}, 201);
  post(cli, "/api/v1/projects/units/cycles", {{"cycle", "u-4"}, {"results", {result("a", "passed"), result("b", "passed")}}}, 201);
  for (const char* id : {"g-1", "g-2"}) {
    post(cli, "/api/v1/projects/green/cycles", {{"cycle", id}, {"results", {result("a", "passed")}}}, 201);
  }
  // The daemon: one count of runs behind both tables, whatever the cycles in between.
  const json next = qprio::testing::get_json(daemon, "/api/v1/projects/units/next");
  const json tests = qprio::testing::get_json(daemon, "/api/v1/projects/units/tests");
  for (const auto& n : next["order"]) {
    for (const auto& t : tests["tests"]) {
      if (t["test"] == n["test"]) {
        EXPECT_EQ(n["runs_since_failure"], t["runs_since_failure"]) << n["test"];
      }
    }
    if (n["test"] == "a") {
      EXPECT_EQ(n["last_failure_cycles_ago"], 4) << "failed in the 4th newest cycle";
      EXPECT_EQ(n["runs_since_failure"], 1) << "one run after it";
    }
  }

  const json visits = json::array({{{"name", "units"}, {"path", "/ui/projects/units"}},
                                    {{"name", "green"}, {"path", "/ui/projects/green"}}});
  const json seen = run_browser(daemon, visits)["visits"];
  const json& page = seen["units"];
  expect_clean(page, "units");
  std::string next_a, tests_a;
  for (const auto& row : page["next_rows"]) {
    if (row[1] == "a") {
      next_a = row[3];
      EXPECT_NE(row[2].get<std::string>().find("failed 1 run ago"), std::string::npos) << row;
      EXPECT_NE(row[2].get<std::string>().find("1 failure in its last 10 runs"), std::string::npos) << row;
    }
    if (row[1] == "b") {
      EXPECT_EQ(row[3], "never") << row;
    }
  }
  for (const auto& row : page["tests_table"]) {
    if (row[0] == "a") tests_a = row[5];
  }
  EXPECT_EQ(next_a, "1 run ago");
  EXPECT_EQ(tests_a, "1 run ago (u-1)") << "the same words and unit as the next order, with the cycle id";
  EXPECT_EQ(page["detection_hint"], "(1 cycle, 1 failure)");
  const std::string text = page["body_text"];
  for (const char* wrong : {"1 runs", "1 failures", "1 cycles", "1 tests", "cycles ago"}) {
    EXPECT_EQ(text.find(wrong), std::string::npos) << "'" << wrong << "' in " << text;
  }
  expect_cycle_id_ticks(page["axes"], "quality-chart", qprio::testing::get_json(daemon, "/api/v1/projects/units/series")["cycles"]);

  // One failing cycle: the shares are replayed, the targets say why they have no share.
  const json answer = qprio::testing::get_json(daemon, "/api/v1/projects/units" + kSubsetsQuery);
  ASSERT_EQ(answer["cycles"], 1) << answer.dump();
  for (const auto& c : answer["confidence"]) EXPECT_TRUE(c["share"].is_null()) << c;
  expect_subsets_shown(page, answer);
  EXPECT_NE(page["subsets_note"].get<std::string>().find("Failing cycles replayed: 1 (all there are so far"), std::string::npos)
      << page["subsets_note"];

  expect_clean(seen["green"], "green");
  ASSERT_TRUE(seen["green"]["subsets_state"].is_string()) << seen["green"]["body_text"];
  EXPECT_NE(seen["green"]["subsets_state"].get<std::string>().find("No failing cycles evaluated yet"), std::string::npos)
      << seen["green"]["subsets_state"];
  EXPECT_EQ(seen["green"]["subsets_rows"], json::array());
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
  EXPECT_EQ(seen["auth"], "token");
  EXPECT_TRUE(seen["logout_visible"]) << "a session to end: the header offers Log out";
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
