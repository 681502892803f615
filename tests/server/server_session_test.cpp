// The dashboard's session cookies (server/http/session.h): issued values verify until they expire, any change to
// the expiry or the MAC is refused, another process's secret is refused, and the Cookie header is parsed
// with other cookies around it.
#include <gtest/gtest.h>

#include <string>

#include "server/http/session.h"

namespace qprio::server {
namespace {

constexpr std::int64_t kNow = 1'800'000'000;

TEST(SessionKeys, AnIssuedValueIsValidUntilItExpires) {
  const SessionKeys keys;
  const std::string v = keys.issue(kNow);
  EXPECT_TRUE(keys.valid(v, kNow));
  EXPECT_TRUE(keys.valid(v, kNow + SessionKeys::kLifetime.count() - 1));
  EXPECT_FALSE(keys.valid(v, kNow + SessionKeys::kLifetime.count()));
  EXPECT_EQ(v.substr(0, v.find('.')), std::to_string(kNow + SessionKeys::kLifetime.count()));
}

TEST(SessionKeys, AnAlteredExpiryOrMacIsRefused) {
  const SessionKeys keys;
  const std::string v = keys.issue(kNow);
  const auto dot = v.find('.');
  EXPECT_FALSE(keys.valid(std::to_string(kNow + 10 * SessionKeys::kLifetime.count()) + v.substr(dot), kNow));
  std::string flipped = v;
  flipped.back() = flipped.back() == 'a' ? 'b' : 'a';
  EXPECT_FALSE(keys.valid(flipped, kNow));
  EXPECT_FALSE(keys.valid(v.substr(0, v.size() - 1), kNow)) << "a truncated MAC";
  for (const char* junk : {"", ".", "1.", ".abc", "x.y", "-5.00", "123456789012345678901.00", "1e9.00"}) {
    EXPECT_FALSE(keys.valid(junk, kNow)) << junk;
  }
}

TEST(SessionKeys, AnotherProcessesSecretIsRefused) {
  const SessionKeys a, b;
  EXPECT_FALSE(b.valid(a.issue(kNow), kNow)) << "each start draws its own secret";
}

TEST(CookieValue, FindsTheNamedCookieAmongOthers) {
  EXPECT_EQ(cookie_value("qprio_session=abc", "qprio_session"), "abc");
  EXPECT_EQ(cookie_value("a=1; qprio_session=abc; b=2", "qprio_session"), "abc");
  EXPECT_EQ(cookie_value("a=1;qprio_session=x.y", "qprio_session"), "x.y");
  EXPECT_FALSE(cookie_value("xqprio_session=abc", "qprio_session").has_value());
  EXPECT_FALSE(cookie_value("", "qprio_session").has_value());
  EXPECT_FALSE(cookie_value("qprio_session", "qprio_session").has_value());
}

}  // namespace
}  // namespace qprio::server
