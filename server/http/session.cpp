#include "server/http/session.h"

#include <openssl/evp.h>
#include <openssl/hmac.h>
#include <openssl/rand.h>

#include <charconv>
#include <stdexcept>

#include "server/http/auth.h"

namespace qprio::server {

SessionKeys::SessionKeys() {
  if (RAND_bytes(secret_.data(), static_cast<int>(secret_.size())) != 1) {
    throw std::runtime_error("cannot draw the session secret from the system's random generator");
  }
}

std::int64_t SessionKeys::now_unix_seconds() {
  return std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::string SessionKeys::mac_hex(std::string_view message) const {
  unsigned char mac[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  if (HMAC(EVP_sha256(), secret_.data(), static_cast<int>(secret_.size()),
           reinterpret_cast<const unsigned char*>(message.data()), message.size(), mac, &length) == nullptr) {
    throw std::runtime_error("HMAC-SHA256 failed");
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  hex.reserve(2 * length);
  for (unsigned int i = 0; i < length; ++i) {
    hex.push_back(kHex[mac[i] >> 4]);
    hex.push_back(kHex[mac[i] & 15]);
  }
  return hex;
}

std::string SessionKeys::issue(std::int64_t now_unix_seconds) const {
  const std::string expiry = std::to_string(now_unix_seconds + kLifetime.count());
  return std::string(expiry).append(".").append(mac_hex("qprio-session:" + expiry));
}

bool SessionKeys::valid(std::string_view value, std::int64_t now_unix_seconds) const {
  const auto dot = value.find('.');
  if (dot == std::string_view::npos || dot == 0 || dot > 19) return false;
  const std::string_view expiry = value.substr(0, dot);
  std::int64_t until = 0;
  const auto [end, ec] = std::from_chars(expiry.data(), expiry.data() + expiry.size(), until);
  if (ec != std::errc() || end != expiry.data() + expiry.size()) return false;
  const bool authentic = constant_time_equal(value.substr(dot + 1), mac_hex("qprio-session:" + std::string(expiry)));
  return authentic && now_unix_seconds < until;
}

std::optional<std::string_view> cookie_value(std::string_view header, std::string_view name) {
  while (!header.empty()) {
    const auto semi = header.find(';');
    std::string_view pair = header.substr(0, semi);
    header = semi == std::string_view::npos ? std::string_view{} : header.substr(semi + 1);
    while (!pair.empty() && pair.front() == ' ') pair.remove_prefix(1);
    const auto eq = pair.find('=');
    if (eq == std::string_view::npos) continue;
    if (pair.substr(0, eq) == name) return pair.substr(eq + 1);
  }
  return std::nullopt;
}

}  // namespace qprio::server
