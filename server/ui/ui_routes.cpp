#include "server/ui/ui_routes.h"

#include <httplib.h>

#include "server/http/auth.h"
#include "server/ui/ui_assets.h"

namespace qprio::server {

namespace {

UiResponse page(std::string_view name) {
  const ui::Asset* asset = ui::find_asset(name);
  if (asset == nullptr) return {404, "page not found\n", "text/plain; charset=utf-8", {}};
  return {200, std::string(asset->bytes), std::string(asset->content_type), {{"Cache-Control", "no-store"}}};
}

UiResponse redirect(int status, std::string location) {
  return {status, "", "text/plain; charset=utf-8", {{"Location", std::move(location)}, {"Cache-Control", "no-store"}}};
}

std::string percent_encode(std::string_view text) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string out;
  for (const unsigned char c : text) {
    const bool plain = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' ||
                       c == '_' || c == '.' || c == '~' || c == '/';
    if (plain) {
      out.push_back(static_cast<char>(c));
    } else {
      out.push_back('%');
      out.push_back(kHex[c >> 4]);
      out.push_back(kHex[c & 15]);
    }
  }
  return out;
}

std::string session_cookie(std::string_view value, long max_age) {
  return std::string(SessionKeys::kCookieName)
      .append("=")
      .append(value)
      .append("; Path=/; HttpOnly; SameSite=Strict; Max-Age=")
      .append(std::to_string(max_age));
}

}  // namespace

const std::vector<std::pair<std::string, std::string>>& ui_security_headers() {
  static const std::vector<std::pair<std::string, std::string>> headers = {
      {"Content-Security-Policy",
       "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; connect-src 'self'; "
       "form-action 'self'; base-uri 'none'; frame-ancestors 'none'"},
      {"X-Content-Type-Options", "nosniff"},
      {"Referrer-Policy", "no-referrer"},
      {"X-Frame-Options", "DENY"}};
  return headers;
}

std::string safe_next(std::string_view next) {
  const bool ok = next.rfind("/ui/", 0) == 0 && next.find("//") == std::string_view::npos &&
                  next.find('\\') == std::string_view::npos && next.find_first_of("\r\n") == std::string_view::npos;
  return ok ? std::string(next) : std::string("/ui/");
}

UiResponse UiRoutes::login_redirect(std::string_view target) {
  return redirect(302, "/ui/login?next=" + percent_encode(safe_next(target)));
}

UiResponse UiRoutes::handle(const RouteMatch& route, std::string_view method, const std::string& query_next,
                             std::string_view body) const {
  switch (route.id) {
    case RouteId::ui_root:
      return redirect(302, "/ui/");
    case RouteId::ui_projects:
      return page("projects.html");
    case RouteId::ui_project:
      return page("project.html");
    case RouteId::ui_taxi:
      return page("taxi.html");
    case RouteId::ui_login:
      if (method == "POST") return login(body);
      // Without a token there is nothing to log in to: straight on.
      if (!config_.token) return redirect(303, safe_next(query_next));
      return page("login.html");
    case RouteId::ui_logout: {
      UiResponse r = redirect(303, "/ui/login");
      r.headers.emplace_back("Set-Cookie", session_cookie("", 0));
      return r;
    }
    case RouteId::ui_asset: {
      const ui::Asset* asset = ui::find_asset(route.cycle);
      // The HTML pages are served under their routes only.
      if (asset == nullptr || route.cycle.ends_with(".html")) return {404, "no such asset\n", "text/plain; charset=utf-8", {}};
      return {200, std::string(asset->bytes), std::string(asset->content_type), {{"Cache-Control", "no-cache"}}};
    }
    default:
      break;
  }
  return {404, "not found\n", "text/plain; charset=utf-8", {}};
}

UiResponse UiRoutes::login(std::string_view body) const {
  httplib::Params form;
  httplib::detail::parse_query_text(std::string(body), form);
  auto field = [&](const char* key) {
    const auto it = form.find(key);
    return it == form.end() ? std::string() : it->second;
  };
  const std::string next = safe_next(field("next"));
  if (!config_.token) return redirect(303, next);
  const std::string token = field("token");
  if (token.empty() || !constant_time_equal(token, *config_.token)) {
    return redirect(303, "/ui/login?error=1&next=" + percent_encode(next));
  }
  UiResponse r = redirect(303, next);
  r.headers.emplace_back("Set-Cookie",
                         session_cookie(sessions_.issue(SessionKeys::now_unix_seconds()), SessionKeys::kLifetime.count()));
  return r;
}

}  // namespace qprio::server
