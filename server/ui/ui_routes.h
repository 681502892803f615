// UiRoutes: the dashboard's pages, login and embedded assets (server/ui/*), answered by qpriod itself.
// The pages are static HTML whose scripts fetch the /api/v1 JSON; project names and test ids are only ever
// inserted as text by those scripts. Every UI answer carries the security headers (ui_security_headers).
// Whether a page may be shown (token configured, session cookie valid) is decided by HttpApp before this
// is called. Stateless apart from the references it holds; thread-safe.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "server/runtime/config.h"
#include "server/http/router.h"
#include "server/http/session.h"

namespace qprio::server {

// A dashboard answer: like UiResponse, with the headers a page needs (Location, Set-Cookie, caching).
struct UiResponse {
  int status = 200;
  std::string body;
  std::string content_type;
  std::vector<std::pair<std::string, std::string>> headers;
};

// Content-Security-Policy (own origin only, no inline scripts or styles), nosniff, no referrer, no framing.
const std::vector<std::pair<std::string, std::string>>& ui_security_headers();

// Pages that need a session when a token is configured (the login page and the assets do not).
constexpr bool ui_page_needs_session(RouteId id) noexcept {
  return id == RouteId::ui_projects || id == RouteId::ui_project || id == RouteId::ui_taxi;
}

// Where the login page sends the browser after a login: `next` when it is a dashboard path of this
// origin ("/ui/..." without a scheme, host or backslash trick), else "/ui/".
std::string safe_next(std::string_view next);

class UiRoutes {
 public:
  UiRoutes(const Config& config, const SessionKeys& sessions) : config_(config), sessions_(sessions) {}

  // `query_next` is the page's ?next= parameter, `body` the POSTed login form.
  UiResponse handle(const RouteMatch& route, std::string_view method, const std::string& query_next,
                     std::string_view body) const;

  // 302 to the login page, coming back to `target` afterwards.
  static UiResponse login_redirect(std::string_view target);

 private:
  UiResponse login(std::string_view body) const;
  const Config& config_;
  const SessionKeys& sessions_;
};

}  // namespace qprio::server
