// Bearer-token checks: constant_time_equal and bearer_matches (scheme case, spaces, empty and prefix tokens).
#include <gtest/gtest.h>

#include <string>

#include "server/http/auth.h"

namespace qprio::server {
namespace {

TEST(ConstantTimeEqual, EqualStringsAreEqual) {
  EXPECT_TRUE(constant_time_equal("", ""));
  EXPECT_TRUE(constant_time_equal("secret", "secret"));
  const std::string with_nul("a\0b", 3);
  EXPECT_TRUE(constant_time_equal(with_nul, std::string("a\0b", 3)));
}

TEST(ConstantTimeEqual, DifferentStringsAreNot) {
  EXPECT_FALSE(constant_time_equal("secret", "secreT"));
  EXPECT_FALSE(constant_time_equal("secret", "Secret"));
  EXPECT_FALSE(constant_time_equal("a", ""));
  EXPECT_FALSE(constant_time_equal("", "a"));
}

TEST(ConstantTimeEqual, APrefixOrAnExtensionIsNotEqual) {
  EXPECT_FALSE(constant_time_equal("secret", "secret2"));
  EXPECT_FALSE(constant_time_equal("secret2", "secret"));
  // Padding with NUL must not make a shorter string match.
  EXPECT_FALSE(constant_time_equal("abc", std::string("abc\0", 4)));
  EXPECT_FALSE(constant_time_equal(std::string("abc\0", 4), "abc"));
}

TEST(ConstantTimeEqual, HighBytesCompareByValue) {
  EXPECT_TRUE(constant_time_equal("\xff\x80", "\xff\x80"));
  EXPECT_FALSE(constant_time_equal("\xff\x80", "\xff\x81"));
}

TEST(BearerMatches, AcceptsTheExactToken) {
  EXPECT_TRUE(bearer_matches("Bearer s3cret", "s3cret"));
}

TEST(BearerMatches, SchemeIsCaseInsensitive) {
  EXPECT_TRUE(bearer_matches("bearer s3cret", "s3cret"));
  EXPECT_TRUE(bearer_matches("BEARER s3cret", "s3cret"));
  EXPECT_TRUE(bearer_matches("BeArEr s3cret", "s3cret"));
}

TEST(BearerMatches, TokenIsCaseSensitive) {
  EXPECT_FALSE(bearer_matches("Bearer S3CRET", "s3cret"));
}

TEST(BearerMatches, ExtraSpacesAroundTheTokenAreIgnored) {
  EXPECT_TRUE(bearer_matches("Bearer   s3cret", "s3cret"));
  EXPECT_TRUE(bearer_matches("Bearer s3cret  ", "s3cret"));
}

TEST(BearerMatches, OtherSchemesAreRefused) {
  EXPECT_FALSE(bearer_matches("Basic s3cret", "s3cret"));
  EXPECT_FALSE(bearer_matches("Token s3cret", "s3cret"));
  EXPECT_FALSE(bearer_matches("s3cret", "s3cret"));
  EXPECT_FALSE(bearer_matches("Bearers3cret", "s3cret"));
  EXPECT_FALSE(bearer_matches("Bearer\ts3cret", "s3cret"));
  EXPECT_FALSE(bearer_matches(" Bearer s3cret", "s3cret"));
}

TEST(BearerMatches, MissingOrEmptyCredentialsAreRefused) {
  EXPECT_FALSE(bearer_matches("", "s3cret"));
  EXPECT_FALSE(bearer_matches("Bearer", "s3cret"));
  EXPECT_FALSE(bearer_matches("Bearer ", "s3cret"));
  EXPECT_FALSE(bearer_matches("Bearer    ", "s3cret"));
}

TEST(BearerMatches, AnEmptyConfiguredTokenMatchesNothing) {
  EXPECT_FALSE(bearer_matches("Bearer ", ""));
  EXPECT_FALSE(bearer_matches("Bearer x", ""));
  EXPECT_FALSE(bearer_matches("", ""));
}

TEST(BearerMatches, PrefixesAndExtensionsOfTheTokenAreRefused) {
  EXPECT_FALSE(bearer_matches("Bearer s3cre", "s3cret"));
  EXPECT_FALSE(bearer_matches("Bearer s3cret2", "s3cret"));
  EXPECT_FALSE(bearer_matches("Bearer s3cret s3cret", "s3cret"));
}

TEST(BearerMatches, ATokenWithInnerSpacesMustMatchExactly) {
  EXPECT_TRUE(bearer_matches("Bearer a b", "a b"));
  EXPECT_FALSE(bearer_matches("Bearer a  b", "a b"));
}

}  // namespace
}  // namespace qprio::server
