// SessionKeys: the dashboard's login sessions. A browser cannot send a bearer header when it navigates, so
// after the login page has checked the token the daemon hands out a cookie holding an expiry and the
// HMAC-SHA256 of that expiry under a secret drawn at start-up: nothing is stored per session, a restart
// logs every browser out, and a cookie cannot be forged or extended without the secret.
// Immutable after construction; thread-safe.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace qprio::server {

class SessionKeys {
 public:
  static constexpr std::string_view kCookieName = "qprio_session";
  static constexpr std::chrono::seconds kLifetime{12 * 3600};

  // Draws the secret from the OS's cryptographic generator; throws std::runtime_error when it cannot.
  SessionKeys();

  // The cookie value for a session that expires kLifetime after `now_unix_seconds`: "<expiry>.<hex hmac>".
  std::string issue(std::int64_t now_unix_seconds) const;
  // True when `value` was issued by this process and has not expired (constant-time MAC comparison).
  bool valid(std::string_view value, std::int64_t now_unix_seconds) const;

  static std::int64_t now_unix_seconds();

 private:
  std::string mac_hex(std::string_view message) const;
  std::array<unsigned char, 32> secret_{};
};

// The value of cookie `name` in a Cookie request header ("a=1; b=2"), if present.
std::optional<std::string_view> cookie_value(std::string_view cookie_header, std::string_view name);

}  // namespace qprio::server
