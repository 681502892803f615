// match_route: every route with its methods, Allow header and label; 404 shapes; cycle ids with '/'; route_names_project.
#include <gtest/gtest.h>

#include <optional>
#include <ostream>
#include <string>

#include "server/http/router.h"

namespace qprio::server {
namespace {

struct Expected {
  const char* path;
  RouteId id;
  const char* label;
  bool get, post, del;
  const char* allow;
  const char* project;
  const char* cycle;
};

// Printed as its path, so the discovered test names are stable (no byte dump of the struct).
void PrintTo(const Expected& e, std::ostream* os) { *os << '"' << e.path << '"'; }

class EveryRoute : public ::testing::TestWithParam<Expected> {};

TEST_P(EveryRoute, MatchesWithItsMethodsAllowHeaderAndParameters) {
  const Expected& e = GetParam();
  const auto m = match_route(e.path);
  ASSERT_TRUE(m.has_value()) << e.path;
  EXPECT_EQ(m->id, e.id);
  EXPECT_EQ(m->label, e.label);
  EXPECT_EQ(m->get, e.get);
  EXPECT_EQ(m->post, e.post);
  EXPECT_EQ(m->del, e.del);
  EXPECT_EQ(m->allow_header(), e.allow);
  EXPECT_EQ(m->project, e.project);
  EXPECT_EQ(m->cycle, e.cycle);
  EXPECT_EQ(m->allows("GET"), e.get);
  EXPECT_EQ(m->allows("HEAD"), e.get);  // GET implies HEAD
  EXPECT_EQ(m->allows("POST"), e.post);
  EXPECT_EQ(m->allows("DELETE"), e.del);
  EXPECT_FALSE(m->allows("PUT"));
  EXPECT_FALSE(m->allows("PATCH"));
  EXPECT_FALSE(m->allows("OPTIONS"));
  EXPECT_FALSE(m->allows("get"));  // methods are case-sensitive
  EXPECT_FALSE(m->allows(""));
}

INSTANTIATE_TEST_SUITE_P(
    Routes, EveryRoute,
    ::testing::Values(
        Expected{"/healthz", RouteId::healthz, "/healthz", true, false, false, "GET, HEAD", "", ""},
        Expected{"/readyz", RouteId::readyz, "/readyz", true, false, false, "GET, HEAD", "", ""},
        Expected{"/metrics", RouteId::metrics, "/metrics", true, false, false, "GET, HEAD", "", ""},
        Expected{"/api/v1/projects", RouteId::projects, "/api/v1/projects", true, false, false, "GET, HEAD", "", ""},
        Expected{"/api/v1/projects/alpha", RouteId::project, "/api/v1/projects/{project}", true, false, true,
                 "GET, HEAD, DELETE", "alpha", ""},
        Expected{"/api/v1/projects/alpha/cycles", RouteId::cycles, "/api/v1/projects/{project}/cycles", false, true,
                 false, "POST", "alpha", ""},
        Expected{"/api/v1/projects/alpha/cycles/c-1", RouteId::cycle, "/api/v1/projects/{project}/cycles/{cycle}",
                 true, false, false, "GET, HEAD", "alpha", "c-1"},
        Expected{"/api/v1/projects/alpha/prioritize", RouteId::prioritize, "/api/v1/projects/{project}/prioritize",
                 true, true, false, "GET, HEAD, POST", "alpha", ""},
        Expected{"/api/v1/projects/alpha/evaluation", RouteId::evaluation, "/api/v1/projects/{project}/evaluation",
                 true, false, false, "GET, HEAD", "alpha", ""},
        Expected{"/api/v1/benchmarks/taxi", RouteId::taxi, "/api/v1/benchmarks/taxi", true, true, false,
                 "GET, HEAD, POST", "", ""},
        Expected{"/api/v1/overview", RouteId::overview, "/api/v1/overview", true, false, false, "GET, HEAD", "", ""},
        Expected{"/api/v1/projects/alpha/next", RouteId::next_order, "/api/v1/projects/{project}/next", true, false,
                 false, "GET, HEAD", "alpha", ""},
        Expected{"/api/v1/projects/alpha/model", RouteId::model, "/api/v1/projects/{project}/model", true, false, false,
                 "GET, HEAD", "alpha", ""},
        Expected{"/api/v1/projects/alpha/series", RouteId::series, "/api/v1/projects/{project}/series", true, false,
                 false, "GET, HEAD", "alpha", ""},
        Expected{"/api/v1/projects/alpha/detection", RouteId::detection, "/api/v1/projects/{project}/detection", true,
                 false, false, "GET, HEAD", "alpha", ""},
        Expected{"/", RouteId::ui_root, "/", true, false, false, "GET, HEAD", "", ""},
        Expected{"/ui", RouteId::ui_projects, "/ui/", true, false, false, "GET, HEAD", "", ""},
        Expected{"/ui/", RouteId::ui_projects, "/ui/", true, false, false, "GET, HEAD", "", ""},
        Expected{"/ui/projects/alpha", RouteId::ui_project, "/ui/projects/{project}", true, false, false, "GET, HEAD",
                 "alpha", ""},
        Expected{"/ui/taxi", RouteId::ui_taxi, "/ui/taxi", true, false, false, "GET, HEAD", "", ""},
        Expected{"/ui/login", RouteId::ui_login, "/ui/login", true, true, false, "GET, HEAD, POST", "", ""},
        Expected{"/ui/logout", RouteId::ui_logout, "/ui/logout", false, true, false, "POST", "", ""},
        Expected{"/ui/assets/common.js", RouteId::ui_asset, "/ui/assets/{name}", true, false, false, "GET, HEAD", "",
                 "common.js"}));

class NoRoute : public ::testing::TestWithParam<const char*> {};

TEST_P(NoRoute, IsNotMatched) { EXPECT_FALSE(match_route(GetParam()).has_value()) << GetParam(); }

INSTANTIATE_TEST_SUITE_P(
    UnknownPaths, NoRoute,
    ::testing::Values("", "healthz", "/ui//", "/ui/projects", "/ui/projects/", "/ui/projects/a/b", "/ui/assets/",
                      "/ui/assets/a/b", "/ui/other", "/UI/", "/api/v1/overview/", "/api/v1/projects/alpha/next/", "api/v1/projects", "/nope", "/healthz/", "/readyz/x", "/metrics/",
                      "/api", "/api/v1", "/api/v1/", "/api/v2/projects", "/v1/projects", "/api/v1/other",
                      "/api/v1/projects/", "/api/v1/projects//", "/api/v1/projects//cycles",
                      "/api/v1/projects//cycles/c1", "/api/v1/projects//prioritize", "/api/v1/projects/alpha/",
                      "/api/v1/projects/alpha/cycles/", "/api/v1/projects/alpha/prioritize/",
                      "/api/v1/projects/alpha/evaluation/", "/api/v1/projects/alpha/unknown",
                      "/api/v1/projects/alpha/prioritize/x", "/api/v1/projects/alpha/evaluation/x",
                      "/api/v1/benchmarks", "/api/v1/benchmarks/", "/api/v1/benchmarks/taxi/",
                      "/api/v1/benchmarks/other", "//healthz", "/API/v1/projects", "/api/v1/Projects",
                      "/api/v1/projects/alpha/Cycles"));

TEST(RouterCycleId, KeepsEverythingAfterCyclesIncludingSlashes) {
  const auto m = match_route("/api/v1/projects/alpha/cycles/refs/heads/main/42");
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->id, RouteId::cycle);
  EXPECT_EQ(m->project, "alpha");
  EXPECT_EQ(m->cycle, "refs/heads/main/42");
}

TEST(RouterCycleId, KeepsATrailingSlashAndEmptySegmentsOfTheId) {
  const auto trailing = match_route("/api/v1/projects/alpha/cycles/a/");
  ASSERT_TRUE(trailing.has_value());
  EXPECT_EQ(trailing->cycle, "a/");
  const auto doubled = match_route("/api/v1/projects/alpha/cycles/a//b");
  ASSERT_TRUE(doubled.has_value());
  EXPECT_EQ(doubled->cycle, "a//b");
}

TEST(RouterCycleId, AnIdNamedLikeARouteIsStillAnId) {
  const auto m = match_route("/api/v1/projects/alpha/cycles/prioritize");
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->id, RouteId::cycle);
  EXPECT_EQ(m->cycle, "prioritize");
}

TEST(RouterProject, TheProjectSegmentIsTakenVerbatim) {
  // The router does not validate names (the routes do, answering 400 invalid_project).
  const auto m = match_route("/api/v1/projects/-not valid!/cycles");
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->id, RouteId::cycles);
  EXPECT_EQ(m->project, "-not valid!");
  const auto dotted = match_route("/api/v1/projects/a.b_c-d/evaluation");
  ASSERT_TRUE(dotted.has_value());
  EXPECT_EQ(dotted->project, "a.b_c-d");
}

TEST(RouterProject, RouteNamesProjectExactlyForTheProjectRoutes) {
  EXPECT_FALSE(route_names_project(RouteId::healthz));
  EXPECT_FALSE(route_names_project(RouteId::readyz));
  EXPECT_FALSE(route_names_project(RouteId::metrics));
  EXPECT_FALSE(route_names_project(RouteId::projects));
  EXPECT_FALSE(route_names_project(RouteId::taxi));
  EXPECT_TRUE(route_names_project(RouteId::project));
  EXPECT_TRUE(route_names_project(RouteId::cycles));
  EXPECT_TRUE(route_names_project(RouteId::cycle));
  EXPECT_TRUE(route_names_project(RouteId::prioritize));
  EXPECT_TRUE(route_names_project(RouteId::evaluation));
  EXPECT_TRUE(route_names_project(RouteId::next_order));
  EXPECT_TRUE(route_names_project(RouteId::detection));
  EXPECT_FALSE(route_names_project(RouteId::overview));
  // A dashboard page shows the API's refusal of a bad name instead of answering JSON itself.
  EXPECT_FALSE(route_names_project(RouteId::ui_project));
  EXPECT_TRUE(route_is_ui(RouteId::ui_project));
  EXPECT_FALSE(route_is_ui(RouteId::detection));
  static_assert(route_names_project(RouteId::cycle));
}

TEST(RouterLabels, AreDistinctPerRouteAndTheUnmatchedLabelIsNoneOfThem) {
  const char* paths[] = {"/healthz", "/readyz", "/metrics", "/api/v1/projects", "/api/v1/projects/p",
                         "/api/v1/projects/p/cycles", "/api/v1/projects/p/cycles/c", "/api/v1/projects/p/prioritize",
                         "/api/v1/projects/p/evaluation", "/api/v1/benchmarks/taxi"};
  std::vector<std::string> labels;
  for (const char* p : paths) {
    const auto m = match_route(p);
    ASSERT_TRUE(m.has_value()) << p;
    EXPECT_NE(m->label, kUnmatchedRoute);
    for (const auto& seen : labels) EXPECT_NE(seen, m->label);
    labels.emplace_back(m->label);
  }
  // Labels are templates: two projects share one label (bounded metric cardinality).
  EXPECT_EQ(match_route("/api/v1/projects/a/cycles")->label, match_route("/api/v1/projects/b/cycles")->label);
}

TEST(RouterAllowHeader, OfARouteWithNoMethodIsEmpty) {
  RouteMatch m{RouteId::healthz, "/x", {}, {}};
  EXPECT_EQ(m.allow_header(), "");
  EXPECT_FALSE(m.allows("GET"));
}

}  // namespace
}  // namespace qprio::server
