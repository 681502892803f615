#include "server/http/router.h"

#include <array>
#include <vector>

namespace qprio::server {

bool RouteMatch::allows(std::string_view method) const noexcept {
  if (method == "GET" || method == "HEAD") return get;
  if (method == "POST") return post;
  if (method == "DELETE") return del;
  if (method == "PUT") return put;
  return false;
}

std::string RouteMatch::allow_header() const {
  std::string out;
  auto add = [&](const char* m) {
    if (!out.empty()) out += ", ";
    out += m;
  };
  if (get) {
    add("GET");
    add("HEAD");
  }
  if (post) add("POST");
  if (put) add("PUT");
  if (del) add("DELETE");
  return out;
}

namespace {

std::vector<std::string_view> split_path(std::string_view path) {
  std::vector<std::string_view> parts;
  if (path.empty() || path.front() != '/') return parts;
  path.remove_prefix(1);
  while (true) {
    const auto slash = path.find('/');
    parts.push_back(path.substr(0, slash));
    if (slash == std::string_view::npos) break;
    path.remove_prefix(slash + 1);
  }
  return parts;
}

RouteMatch make(RouteId id, std::string_view label, bool get, bool post, bool del, std::string project = {}) {
  RouteMatch m{id, label, std::move(project), {}};
  m.get = get;
  m.post = post;
  m.del = del;
  return m;
}

// The dashboard's pages: "/", "/ui/", "/ui/projects/{project}", "/ui/taxi", "/ui/login", "/ui/logout",
// "/ui/assets/{name}". The project of a page is not checked here: the page shows the API's refusal.
std::optional<RouteMatch> match_ui_route(const std::vector<std::string_view>& parts) {
  const std::size_t n = parts.size();
  if (n == 1 && parts[0].empty()) return make(RouteId::ui_root, "/", true, false, false);
  if (parts[0] != "ui") return std::nullopt;
  if (n == 1 || (n == 2 && parts[1].empty())) return make(RouteId::ui_projects, "/ui/", true, false, false);
  if (n == 2 && parts[1] == "taxi") return make(RouteId::ui_taxi, "/ui/taxi", true, false, false);
  if (n == 2 && parts[1] == "login") return make(RouteId::ui_login, "/ui/login", true, true, false);
  if (n == 2 && parts[1] == "logout") return make(RouteId::ui_logout, "/ui/logout", false, true, false);
  if (n == 3 && parts[1] == "projects" && !parts[2].empty()) {
    return make(RouteId::ui_project, "/ui/projects/{project}", true, false, false, std::string(parts[2]));
  }
  if (n == 3 && parts[1] == "assets" && !parts[2].empty()) {
    auto m = make(RouteId::ui_asset, "/ui/assets/{name}", true, false, false);
    m.cycle = std::string(parts[2]);
    return m;
  }
  return std::nullopt;
}

}  // namespace

std::optional<RouteMatch> match_route(std::string_view path) {
  const auto parts = split_path(path);
  const std::size_t n = parts.size();
  if (n >= 1 && (parts[0].empty() || parts[0] == "ui")) return match_ui_route(parts);
  if (n == 1) {
    if (parts[0] == "healthz") return make(RouteId::healthz, "/healthz", true, false, false);
    if (parts[0] == "readyz") return make(RouteId::readyz, "/readyz", true, false, false);
    if (parts[0] == "metrics") return make(RouteId::metrics, "/metrics", true, false, false);
    return std::nullopt;
  }
  if (n < 3 || parts[0] != "api" || parts[1] != "v1") return std::nullopt;
  if (parts[2] == "benchmarks") {
    if (n == 4 && parts[3] == "taxi") return make(RouteId::taxi, "/api/v1/benchmarks/taxi", true, true, false);
    return std::nullopt;
  }
  if (n == 3 && parts[2] == "overview") return make(RouteId::overview, "/api/v1/overview", true, false, false);
  if (parts[2] != "projects") return std::nullopt;
  if (n == 3) return make(RouteId::projects, "/api/v1/projects", true, false, false);
  // An empty segment (".../projects//cycles") is no project at all.
  if (parts[3].empty()) return std::nullopt;
  std::string project(parts[3]);
  if (n == 4) return make(RouteId::project, "/api/v1/projects/{project}", true, false, true, std::move(project));
  // A cycle id may hold '/', so everything after ".../cycles/" is the id.
  if (n >= 6 && parts[4] == "cycles") {
    const std::string_view prefix = parts[4];
    const auto start = static_cast<std::size_t>(prefix.data() + prefix.size() + 1 - path.data());
    std::string cycle(path.substr(start));
    if (cycle.empty()) return std::nullopt;
    auto m = make(RouteId::cycle, "/api/v1/projects/{project}/cycles/{cycle}", true, false, false, std::move(project));
    m.cycle = std::move(cycle);
    return m;
  }
  // A test id may hold '/' too ("tests/test_api.py::test_get"): everything after ".../tests/" is the id.
  if (n >= 6 && parts[4] == "tests") {
    const std::string_view prefix = parts[4];
    const auto start = static_cast<std::size_t>(prefix.data() + prefix.size() + 1 - path.data());
    std::string test(path.substr(start));
    if (test.empty()) return std::nullopt;
    auto m = make(RouteId::test, "/api/v1/projects/{project}/tests/{test}", true, false, false, std::move(project));
    m.test = std::move(test);
    return m;
  }
  if (n != 5) return std::nullopt;
  if (parts[4] == "cycles")
    return make(RouteId::cycles, "/api/v1/projects/{project}/cycles", false, true, false, std::move(project));
  if (parts[4] == "prioritize")
    return make(RouteId::prioritize, "/api/v1/projects/{project}/prioritize", true, true, false, std::move(project));
  if (parts[4] == "evaluation")
    return make(RouteId::evaluation, "/api/v1/projects/{project}/evaluation", true, false, false, std::move(project));
  if (parts[4] == "next")
    return make(RouteId::next_order, "/api/v1/projects/{project}/next", true, false, false, std::move(project));
  if (parts[4] == "model")
    return make(RouteId::model, "/api/v1/projects/{project}/model", true, false, false, std::move(project));
  if (parts[4] == "series")
    return make(RouteId::series, "/api/v1/projects/{project}/series", true, false, false, std::move(project));
  if (parts[4] == "detection")
    return make(RouteId::detection, "/api/v1/projects/{project}/detection", true, false, false, std::move(project));
  if (parts[4] == "tests")
    return make(RouteId::tests, "/api/v1/projects/{project}/tests", true, false, false, std::move(project));
  if (parts[4] == "flaky")
    return make(RouteId::flaky, "/api/v1/projects/{project}/flaky", true, false, false, std::move(project));
  if (parts[4] == "settings") {
    auto m = make(RouteId::settings, "/api/v1/projects/{project}/settings", true, false, false, std::move(project));
    m.put = true;
    return m;
  }
  if (parts[4] == "subsets")
    return make(RouteId::subsets, "/api/v1/projects/{project}/subsets", true, false, false, std::move(project));
  return std::nullopt;
}

}  // namespace qprio::server
