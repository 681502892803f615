// BodyBuffer: small and undeclared bodies are kept on the heap, large declared ones in a mapping; either
// way the bytes read back as appended and kPadding zero bytes follow them, and a body longer than
// declared moves to the heap intact.
#include <gtest/gtest.h>

#include <string>

#include "server/http/body_buffer.h"

namespace qprio::server {
namespace {

std::string pattern(std::size_t n) {
  std::string s(n, '\0');
  for (std::size_t i = 0; i < n; ++i) s[i] = static_cast<char>('a' + i % 26);
  return s;
}

void append_in_pieces(BodyBuffer& body, const std::string& bytes, std::size_t piece) {
  for (std::size_t at = 0; at < bytes.size(); at += piece) body.append(bytes.data() + at, std::min(piece, bytes.size() - at));
}

TEST(BodyBuffer, ASmallDeclaredBodyIsAString) {
  BodyBuffer body;
  const std::string bytes = pattern(1000);
  body.reserve(bytes.size());
  append_in_pieces(body, bytes, 100);
  EXPECT_FALSE(body.mapped());
  EXPECT_EQ(body.view(), bytes);
}

TEST(BodyBuffer, ALargeDeclaredBodyIsMapped) {
  BodyBuffer body;
  const std::string bytes = pattern(BodyBuffer::kMappedFromBytes + 12345);
  body.reserve(bytes.size());
  append_in_pieces(body, bytes, 4096);
  EXPECT_TRUE(body.mapped());
  EXPECT_EQ(body.size(), bytes.size());
  EXPECT_EQ(body.view(), bytes);
}

TEST(BodyBuffer, AnUndeclaredBodyGrowsAsAString) {
  BodyBuffer body;
  const std::string bytes = pattern(BodyBuffer::kMappedFromBytes * 2);
  append_in_pieces(body, bytes, 65536);
  EXPECT_FALSE(body.mapped());
  EXPECT_EQ(body.view(), bytes);
}

TEST(BodyBuffer, MoreThanDeclaredMovesToTheHeapIntact) {
  BodyBuffer body;
  const std::string bytes = pattern(BodyBuffer::kMappedFromBytes + 5000);
  body.reserve(BodyBuffer::kMappedFromBytes);
  append_in_pieces(body, bytes, 3000);
  EXPECT_FALSE(body.mapped());
  EXPECT_EQ(body.view(), bytes);
}

TEST(BodyBuffer, AnEmptyBodyViewsAsEmpty) {
  BodyBuffer body;
  EXPECT_EQ(body.size(), 0u);
  EXPECT_TRUE(body.view().empty());
  body.reserve(BodyBuffer::kMappedFromBytes);
  EXPECT_EQ(body.size(), 0u);
  EXPECT_TRUE(body.view().empty());
}

// The padding the JSON reader reads past the end: there, and zero, whichever way the body was kept.
void expect_zero_padding(const BodyBuffer& body) {
  const std::string_view view = body.view();
  ASSERT_NE(view.data(), nullptr);
  for (std::size_t k = 0; k < BodyBuffer::kPadding; ++k) EXPECT_EQ(view.data()[view.size() + k], '\0') << k;
}

TEST(BodyBuffer, EveryBodyIsFollowedByZeroPadding) {
  BodyBuffer empty;
  expect_zero_padding(empty);
  BodyBuffer small;
  small.reserve(100);
  append_in_pieces(small, pattern(100), 7);
  expect_zero_padding(small);
  BodyBuffer grown;
  append_in_pieces(grown, pattern(100000), 999);
  expect_zero_padding(grown);
  BodyBuffer mapped;
  const std::string bytes = pattern(BodyBuffer::kMappedFromBytes);
  mapped.reserve(bytes.size());
  append_in_pieces(mapped, bytes, 4096);
  EXPECT_TRUE(mapped.mapped());
  expect_zero_padding(mapped);
  BodyBuffer moved;
  moved.reserve(BodyBuffer::kMappedFromBytes);
  append_in_pieces(moved, bytes + "more", 4096);
  EXPECT_FALSE(moved.mapped());
  expect_zero_padding(moved);
}

}  // namespace
}  // namespace qprio::server
