// The dashboard through a real qpriod: "/" and the pages with their security headers, the embedded assets,
// the dashboard's read endpoints (series, detection curve, next order, model, overview) with their 400s and
// 404s, and the login: with a token the pages redirect to the login page until the session cookie is set,
// and the cookie opens API reads but never writes.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "tests/support/daemon.h"

using nlohmann::json;
using qprio::testing::Daemon;
using qprio::testing::DaemonOptions;

namespace {

constexpr const char* kToken = "dashboard-token-1";
const std::string kXss = "<img src=x onerror=alert(1)>";

json result(const std::string& test, const std::string& verdict, double duration) {
  return {{"test", test}, {"verdict", verdict}, {"duration", duration}};
}

void post_cycle(httplib::Client& cli, const std::string& project, const std::string& id, const json& results) {
  const auto res = cli.Post("/api/v1/projects/" + project + "/cycles", json({{"cycle", id}, {"results", results}}).dump(),
                            "application/json");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 201) << res->body;
}

// Five cycles: a fails in 1, 3 and 4 (slow test), b in 4; cycle 2 and 5 pass.
void post_history(httplib::Client& cli, const std::string& project) {
  for (int c = 1; c <= 5; ++c) {
    const bool a_fails = c == 1 || c == 3 || c == 4;
    post_cycle(cli, project, std::string("c").append(std::to_string(c)),
               json::array({result("a", a_fails ? "failed" : "passed", 4.0), result("b", c == 4 ? "failed" : "passed", 1.0),
                            result(kXss, "passed", 2.0), result("skip", "skipped", 0.0)}));
  }
}

json get_ok(httplib::Client& cli, const std::string& path) {
  const auto res = cli.Get(path);
  EXPECT_TRUE(res) << path;
  if (!res) return json();
  EXPECT_EQ(res->status, 200) << path << ": " << res->body;
  return json::parse(res->body);
}

void expect_error(httplib::Client& cli, const std::string& path, int status, const std::string& code,
                  const std::string& names) {
  const auto res = cli.Get(path);
  ASSERT_TRUE(res) << path;
  EXPECT_EQ(res->status, status) << path << ": " << res->body;
  const json body = json::parse(res->body);
  EXPECT_EQ(body["error"]["code"], code) << path;
  EXPECT_NE(body["error"]["message"].get<std::string>().find(names), std::string::npos) << path << ": " << res->body;
}

void expect_ui_headers(const httplib::Result& res, const std::string& what) {
  ASSERT_TRUE(res) << what;
  const std::string csp = res->get_header_value("Content-Security-Policy");
  EXPECT_NE(csp.find("script-src 'self'"), std::string::npos) << what << ": " << csp;
  EXPECT_NE(csp.find("default-src 'none'"), std::string::npos) << what;
  EXPECT_EQ(csp.find("unsafe-inline"), std::string::npos) << what;
  EXPECT_EQ(csp.find("http"), std::string::npos) << what << ": no external origin";
  EXPECT_EQ(res->get_header_value("X-Content-Type-Options"), "nosniff") << what;
  EXPECT_EQ(res->get_header_value("Referrer-Policy"), "no-referrer") << what;
}

std::string session_cookie_of(const httplib::Result& res) {
  const std::string set = res->get_header_value("Set-Cookie");
  const auto end = set.find(';');
  return set.substr(0, end);  // "qprio_session=..."
}

}  // namespace

TEST(DashboardPages, RootRedirectsToTheUiAndEveryPageCarriesTheSecurityHeaders) {
  Daemon daemon;
  auto cli = daemon.client();
  const auto root = cli.Get("/");
  ASSERT_TRUE(root);
  EXPECT_EQ(root->status, 302);
  EXPECT_EQ(root->get_header_value("Location"), "/ui/");
  expect_ui_headers(root, "/");
  for (const char* path : {"/ui/", "/ui", "/ui/projects/web", "/ui/taxi", "/ui/assets/style.css", "/ui/assets/common.js",
                           "/ui/assets/chart.min.js", "/ui/assets/nope.js", "/ui/nope"}) {
    expect_ui_headers(cli.Get(path), path);
  }
  const auto page = cli.Get("/ui/projects/web");
  EXPECT_EQ(page->status, 200);
  EXPECT_EQ(page->get_header_value("Content-Type"), "text/html; charset=utf-8");
  EXPECT_EQ(page->body.find("<script>"), std::string::npos) << "no inline script";
  EXPECT_NE(page->body.find("<script src=\"/ui/assets/project.js\"></script>"), std::string::npos);
  const auto chart = cli.Get("/ui/assets/chart.min.js");
  EXPECT_EQ(chart->status, 200);
  EXPECT_EQ(chart->get_header_value("Content-Type"), "text/javascript; charset=utf-8");
  EXPECT_GT(chart->body.size(), 100000u) << "Chart.js is embedded whole";
  EXPECT_EQ(cli.Get("/ui/assets/nope.js")->status, 404);
  EXPECT_EQ(cli.Get("/ui/assets/project.html")->status, 404) << "pages only under their routes";
  EXPECT_EQ(cli.Post("/ui/", "", "text/plain")->status, 405);
}

TEST(DashboardPages, ABrowserAcceptingBrotliGetsGzip) {
  // Brotli at cpp-httplib's quality 11 took seconds for Chart.js; gzip takes milliseconds.
  Daemon daemon;
  auto cli = daemon.client();
  cli.set_decompress(false);
  const auto res = cli.Get("/ui/assets/chart.min.js", {{"Accept-Encoding", "gzip, deflate, br"}});
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_EQ(res->get_header_value("Content-Encoding"), "gzip");
  EXPECT_LT(res->body.size(), 100000u) << "compressed";
  const auto only_br = cli.Get("/api/v1/projects", {{"Accept-Encoding", "br;q=1.0"}});
  ASSERT_TRUE(only_br);
  EXPECT_EQ(only_br->status, 200);
  EXPECT_FALSE(only_br->has_header("Content-Encoding")) << "identity when brotli was all it accepted";
}

TEST(DashboardApi, SeriesHasOneRowPerEvaluatedCycleWithItsTestTime) {
  Daemon daemon;
  auto cli = daemon.client();
  post_history(cli, "web");
  const json rows = get_ok(cli, "/api/v1/projects/web/series")["cycles"];
  ASSERT_EQ(rows.size(), 5u);
  const json evaluation = get_ok(cli, "/api/v1/projects/web/evaluation")["cycles"];
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i]["seq"], i + 1);
    EXPECT_EQ(rows[i]["cycle"], evaluation[i]["cycle"]);
    EXPECT_EQ(rows[i]["apfdc"], evaluation[i]["apfdc"]);
    EXPECT_EQ(rows[i]["baseline_apfdc"], evaluation[i]["baseline_apfdc"]);
    EXPECT_EQ(rows[i]["first_failure_seconds"], evaluation[i]["first_failure_seconds"]);
    EXPECT_DOUBLE_EQ(rows[i]["cycle_seconds"].get<double>(), 7.0) << "skipped tests take no time";
    EXPECT_GT(rows[i]["created_at"].get<std::int64_t>(), 0);
  }
  EXPECT_TRUE(rows[1]["apfdc"].is_null()) << "cycle 2 has no failure";
  EXPECT_EQ(get_ok(cli, "/api/v1/projects/web/series?limit=2")["cycles"].size(), 2u);
  EXPECT_EQ(get_ok(cli, "/api/v1/projects/web/series?limit=2")["cycles"][0]["cycle"], "c4") << "the newest, oldest first";
}

TEST(DashboardApi, DetectionCurveRunsFromTheOriginToOneOneAndOptimalIsNeverBelow) {
  Daemon daemon;
  auto cli = daemon.client();
  post_history(cli, "web");
  const json d = get_ok(cli, "/api/v1/projects/web/detection");
  EXPECT_EQ(d["cycles"], 3) << "cycles 1, 3 and 4 failed";
  EXPECT_EQ(d["failures"], 4);
  for (const char* name : {"qprio", "baseline", "optimal"}) {
    const json& curve = d[name];
    ASSERT_EQ(curve.size(), 101u) << name;
    EXPECT_DOUBLE_EQ(curve[0][0].get<double>(), 0.0);
    EXPECT_DOUBLE_EQ(curve.back()[0].get<double>(), 1.0) << name;
    EXPECT_DOUBLE_EQ(curve.back()[1].get<double>(), 1.0) << name << ": every failure found by the end";
    for (std::size_t k = 1; k < curve.size(); ++k) {
      EXPECT_GE(curve[k][1].get<double>(), curve[k - 1][1].get<double>()) << name << " is monotone";
      EXPECT_GE(d["optimal"][k][1].get<double>() + 1e-12, curve[k][1].get<double>()) << name << " at " << k;
    }
  }
  // Cycle 1 (a fails, 4 s of 7 s): optimal finds it at 4/7; cycle 4 (a 4 s, b 1 s): at 1/7 and 5/7.
  // At x = 0.15 the optimal curve has found half of cycle 4's failures only: (0 + 0 + 0.5) / 3.
  EXPECT_NEAR(d["optimal"][15][1].get<double>(), 0.5 / 3, 1e-9);
  EXPECT_EQ(get_ok(cli, "/api/v1/projects/web/detection?cycles=1")["cycles"], 1);
}

TEST(DashboardApi, NextOrderIsGetPrioritizesOrderWithItsReasons) {
  Daemon daemon;
  auto cli = daemon.client();
  post_history(cli, "web");
  const json next = get_ok(cli, "/api/v1/projects/web/next");
  const json order = get_ok(cli, "/api/v1/projects/web/prioritize?limit=50")["order"];
  ASSERT_EQ(next["order"].size(), order.size());
  for (std::size_t i = 0; i < order.size(); ++i) EXPECT_EQ(next["order"][i]["test"], order[i]);
  EXPECT_EQ(next["tests"], 4) << "the skipped test is one of the recent tests too";
  for (const auto& t : next["order"]) {
    if (t["test"] == "a") {
      EXPECT_EQ(t["last_failure_cycles_ago"], 2) << "failed in cycle 4 of 5";
      EXPECT_EQ(t["failures_last_10"], 3);
      EXPECT_EQ(t["new_test"], false);
      EXPECT_DOUBLE_EQ(t["expected_duration"].get<double>(), 4.0);
    }
    if (t["test"] == kXss) {
      EXPECT_TRUE(t["last_failure_cycles_ago"].is_null());
    }
    if (t["test"] == "skip") {
      EXPECT_EQ(t["new_test"], false) << "recorded only as skipped: known, not new (as prioritize's new_tests)";
    }
  }
  EXPECT_EQ(get_ok(cli, "/api/v1/projects/web/next?limit=1")["order"].size(), 1u);
  EXPECT_EQ(get_ok(cli, "/api/v1/projects/web/next?limit=1")["order"][0]["test"], order[0]);
}

TEST(DashboardApi, ModelAndOverviewReportWhatWasLearned) {
  Daemon daemon;
  auto cli = daemon.client();
  post_history(cli, "web");
  const json m = get_ok(cli, "/api/v1/projects/web/model");
  EXPECT_EQ(m["model_version"], 5);
  EXPECT_EQ(m["cycles_seen"], 5);
  EXPECT_EQ(m["failing_cycles"], 3);
  EXPECT_GT(m["pairs_trained"].get<int>(), 0);
  EXPECT_TRUE(m["hyperparameters"].contains("min_failing_cycles"));
  post_cycle(cli, "quiet", "q1", json::array({result("x", "passed", 1.0)}));
  const json o = get_ok(cli, "/api/v1/overview");
  ASSERT_EQ(o["projects"].size(), 2u);
  const json& quiet = o["projects"][0];
  EXPECT_EQ(quiet["project"], "quiet");
  EXPECT_TRUE(quiet["mean_apfdc"].is_null());
  EXPECT_EQ(quiet["failing_cycles"], 0);
  const json& web = o["projects"][1];
  EXPECT_EQ(web["cycles"], 5);
  EXPECT_EQ(web["last_cycle"], "c5");
  EXPECT_EQ(web["failing_cycles"], 3);
  EXPECT_EQ(web["apfdc_trend"].size(), 3u);
  double sum = 0;
  const json series = get_ok(cli, "/api/v1/projects/web/series");
  for (const auto& row : series["cycles"]) {
    if (!row["apfdc"].is_null()) sum += row["apfdc"].get<double>();
  }
  EXPECT_NEAR(web["mean_apfdc"].get<double>(), sum / 3, 1e-12);
}

TEST(DashboardApi, UnknownProjectIs404AndBadParametersAre400NamingThem) {
  Daemon daemon;
  auto cli = daemon.client();
  post_history(cli, "web");
  for (const char* route : {"next", "model", "series", "detection"}) {
    expect_error(cli, std::string("/api/v1/projects/nope/").append(route), 404, "project_not_found", "nope");
    expect_error(cli, std::string("/api/v1/projects/-bad/").append(route), 400, "invalid_project", "");
  }
  for (const char* bad : {"0", "1001", "-1", "x", "1.5", ""}) {
    expect_error(cli, std::string("/api/v1/projects/web/next?limit=").append(bad), 400, "invalid_request", "limit");
    expect_error(cli, std::string("/api/v1/projects/web/detection?cycles=").append(bad), 400, "invalid_request", "cycles");
  }
  expect_error(cli, "/api/v1/projects/web/series?limit=10001", 400, "invalid_request", "limit");
  expect_error(cli, "/api/v1/projects/web/series?limit=0", 400, "invalid_request", "limit");
  expect_error(cli, "/api/v1/projects/web/series?limit=1&limit=2", 400, "invalid_request", "limit");
  const auto post = cli.Post("/api/v1/projects/web/series", "{}", "application/json");
  EXPECT_EQ(post->status, 405);
}

TEST(DashboardLogin, WithATokenPagesRedirectToTheLoginPageUntilTheCookieIsSet) {
  Daemon daemon(DaemonOptions::with_env({{"QPRIO_TOKEN", kToken}}));
  auto cli = daemon.client(kToken);
  post_history(cli, "web");
  auto anon = daemon.client();
  for (const char* page : {"/ui/", "/ui/projects/web", "/ui/taxi"}) {
    const auto res = anon.Get(page);
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 302) << page;
    EXPECT_EQ(res->get_header_value("Location").rfind("/ui/login?next=", 0), 0u) << res->get_header_value("Location");
    expect_ui_headers(res, page);
  }
  // The page's query comes back after the login (cpp-httplib's client hands Location out percent-decoded;
  // on the wire it is /ui/login?next=/ui/projects/web%3Fx%3D1).
  EXPECT_EQ(anon.Get("/ui/projects/web?x=1")->get_header_value("Location"), "/ui/login?next=/ui/projects/web?x=1");
  EXPECT_EQ(anon.Get("/ui/login")->status, 200) << "the login page itself is open";
  EXPECT_EQ(anon.Get("/ui/assets/style.css")->status, 200) << "so are its assets";
  EXPECT_EQ(anon.Get("/api/v1/projects/web/series")->status, 401);

  // A wrong token: back to the login page with an error, no cookie.
  const auto wrong = anon.Post("/ui/login", "token=nope&next=%2Fui%2Fprojects%2Fweb", "application/x-www-form-urlencoded");
  ASSERT_TRUE(wrong);
  EXPECT_EQ(wrong->status, 303);
  EXPECT_EQ(wrong->get_header_value("Location"), "/ui/login?error=1&next=/ui/projects/web");
  EXPECT_FALSE(wrong->has_header("Set-Cookie"));

  const auto ok = anon.Post("/ui/login", std::string("token=").append(kToken).append("&next=%2Fui%2Fprojects%2Fweb"),
                            "application/x-www-form-urlencoded");
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->status, 303);
  EXPECT_EQ(ok->get_header_value("Location"), "/ui/projects/web");
  const std::string set = ok->get_header_value("Set-Cookie");
  EXPECT_NE(set.find("HttpOnly"), std::string::npos) << set;
  EXPECT_NE(set.find("SameSite=Strict"), std::string::npos) << set;
  EXPECT_NE(set.find("Path=/"), std::string::npos) << set;
  const std::string cookie = session_cookie_of(ok);
  ASSERT_EQ(cookie.rfind("qprio_session=", 0), 0u) << cookie;

  const httplib::Headers with_cookie = {{"Cookie", "other=1; " + cookie}};
  EXPECT_EQ(anon.Get("/ui/projects/web", with_cookie)->status, 200);
  EXPECT_EQ(anon.Get("/api/v1/projects/web/series", with_cookie)->status, 200) << "the cookie opens API reads";
  EXPECT_EQ(anon.Get("/api/v1/projects/web/prioritize", with_cookie)->status, 200);
  const auto write = anon.Post("/api/v1/projects/web/prioritize", with_cookie, R"({"tests":["a"]})", "application/json");
  EXPECT_EQ(write->status, 401) << "but no write";
  const auto del = anon.Delete("/api/v1/projects/web", with_cookie);
  EXPECT_EQ(del->status, 401);

  // A forged or altered cookie is no session.
  std::string forged = cookie;
  forged.back() = forged.back() == '0' ? '1' : '0';
  EXPECT_EQ(anon.Get("/ui/", {{"Cookie", forged}})->status, 302);
  EXPECT_EQ(anon.Get("/api/v1/projects", {{"Cookie", forged}})->status, 401);
  const std::string later = "qprio_session=99999999999" + cookie.substr(cookie.find('.'));
  EXPECT_EQ(anon.Get("/ui/", {{"Cookie", later}})->status, 302) << "the expiry is part of the MAC";

  // A restart draws a new secret: old cookies end.
  daemon.restart();
  auto again = daemon.client();
  EXPECT_EQ(again.Get("/ui/", with_cookie)->status, 302);
}

TEST(DashboardLogin, LoginNeverRedirectsOffTheDashboard) {
  Daemon daemon(DaemonOptions::with_env({{"QPRIO_TOKEN", kToken}}));
  auto anon = daemon.client();
  for (const char* next : {"https%3A%2F%2Fevil.example%2F", "%2F%2Fevil.example", "%2Fui%2F%2Fevil.example",
                           "%2Fui%2F%5C%5Cevil", "%2Fapi%2Fv1%2Fprojects", "%2Fui%2F%0D%0ASet-Cookie%3Ax"}) {
    const auto res = anon.Post("/ui/login", std::string("token=").append(kToken).append("&next=").append(next),
                               "application/x-www-form-urlencoded");
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 303);
    EXPECT_EQ(res->get_header_value("Location"), "/ui/") << next;
  }
  const auto out = anon.Post("/ui/logout", "", "application/x-www-form-urlencoded");
  EXPECT_EQ(out->status, 303);
  EXPECT_NE(out->get_header_value("Set-Cookie").find("Max-Age=0"), std::string::npos);
}

TEST(DashboardLogin, WithoutATokenPagesAreOpenAndTheLoginPageSendsYouOn) {
  Daemon daemon;
  auto cli = daemon.client();
  EXPECT_EQ(cli.Get("/ui/")->status, 200);
  const auto login = cli.Get("/ui/login?next=%2Fui%2Ftaxi");
  EXPECT_EQ(login->status, 303);
  EXPECT_EQ(login->get_header_value("Location"), "/ui/taxi");
}
