// JSON input: find_excess_depth (limit, brackets and escapes inside strings) and parse_json_body's invalid_json errors with byte positions.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <string>

#include "server/http/api_error.h"
#include "server/http/json_input.h"

namespace qprio::server {
namespace {

std::string nested(std::size_t depth) { return std::string(depth, '[') + std::string(depth, ']'); }

ApiError parse_error_of(const std::string& body) {
  try {
    parse_json_body(body);
  } catch (const ApiError& e) {
    return e;
  }
  ADD_FAILURE() << "expected an ApiError for " << body;
  return ApiError(0, "", "");
}

TEST(FindExcessDepth, AllowsExactlyTheLimit) {
  EXPECT_FALSE(find_excess_depth(nested(5), 5).has_value());
  EXPECT_FALSE(find_excess_depth("", 0).has_value());
  EXPECT_FALSE(find_excess_depth("1", 0).has_value());
}

TEST(FindExcessDepth, ReportsTheByteOfTheFirstBracketBeyondTheLimit) {
  EXPECT_EQ(find_excess_depth(nested(6), 5), 5u);
  EXPECT_EQ(find_excess_depth("[]", 0), 0u);
  EXPECT_EQ(find_excess_depth(R"({"a":{"b":[1]}})", 2), 10u);
}

TEST(FindExcessDepth, CountsDepthNotTotalBrackets) {
  // Many siblings at depth 2 never exceed 2.
  std::string wide = "[";
  for (int i = 0; i < 100; ++i) wide += i == 0 ? "[]" : ",[]";
  wide += "]";
  EXPECT_FALSE(find_excess_depth(wide, 2).has_value());
  EXPECT_FALSE(find_excess_depth(R"({"a":[],"b":{},"c":[{}]})", 3).has_value());
}

TEST(FindExcessDepth, IgnoresBracketsInsideStrings) {
  EXPECT_FALSE(find_excess_depth(R"(["[[[[[[[[{{{{{{{{"])", 1).has_value());
  EXPECT_FALSE(find_excess_depth(R"({"k[[[[":"]]]]{{{{"})", 1).has_value());
}

TEST(FindExcessDepth, AnEscapedQuoteDoesNotEndTheString) {
  // The string is "\"[[[" — the brackets after the escaped quote are still inside it.
  EXPECT_FALSE(find_excess_depth(R"(["\"[[[["])", 1).has_value());
  // An escaped backslash does end before the quote: the bracket after the string counts.
  EXPECT_EQ(find_excess_depth(R"(["\\",[1]])", 1), 6u);
}

TEST(FindExcessDepth, StrayClosingBracketsDoNotGoNegative) {
  // Closers at depth 0 are ignored rather than buying extra depth.
  EXPECT_EQ(find_excess_depth("]]]]" + nested(3), 2), 6u);
}

TEST(ParseJsonBody, ParsesAValidBody) {
  const auto j = parse_json_body(R"({"cycle":"c1","results":[{"test":"a"}]})");
  EXPECT_EQ(j["cycle"], "c1");
  EXPECT_EQ(j["results"][0]["test"], "a");
}

TEST(ParseJsonBody, AcceptsTheMaximumDepth) {
  EXPECT_NO_THROW(parse_json_body(nested(kMaxJsonDepth)));
}

TEST(ParseJsonBody, TooDeepIsInvalidJsonNamingTheByteAndTheLimit) {
  const auto e = parse_error_of(nested(kMaxJsonDepth + 1));
  EXPECT_EQ(e.status(), 400);
  EXPECT_EQ(e.code(), "invalid_json");
  const std::string message = e.what();
  // The 33rd '[' sits at 0-based offset 32: byte 33, counted 1-based like the parser's syntax errors.
  EXPECT_NE(message.find("at byte " + std::to_string(kMaxJsonDepth + 1) + ":"), std::string::npos) << message;
  EXPECT_NE(message.find(std::to_string(kMaxJsonDepth) + " levels"), std::string::npos) << message;
}

TEST(ParseJsonBody, TooDeepIsRefusedEvenWhenTheRestIsGarbage) {
  // The depth check runs first, so a huge unterminated '[' run never reaches the parser.
  const auto e = parse_error_of(std::string(100000, '['));
  EXPECT_EQ(e.code(), "invalid_json");
  EXPECT_NE(std::string(e.what()).find("nested deeper"), std::string::npos) << e.what();
}

TEST(ParseJsonBody, DeepBracketsInsideAStringAreFine) {
  const std::string body = "{\"name\":\"" + std::string(1000, '[') + "\"}";
  EXPECT_EQ(parse_json_body(body)["name"].get<std::string>().size(), 1000u);
}

TEST(ParseJsonBody, SyntaxErrorIsInvalidJsonWithTheParsersBytePosition) {
  const std::string body = R"({"cycle": "c1", x})";
  std::size_t expected_byte = 0;
  try {
    const auto parsed = nlohmann::json::parse(body);
    ADD_FAILURE() << "parsed: " << parsed.dump();
  } catch (const nlohmann::json::parse_error& e) {
    expected_byte = e.byte;
  }
  ASSERT_GT(expected_byte, 0u);
  const auto e = parse_error_of(body);
  EXPECT_EQ(e.status(), 400);
  EXPECT_EQ(e.code(), "invalid_json");
  const std::string message = e.what();
  EXPECT_EQ(message.rfind("malformed JSON at byte " + std::to_string(expected_byte) + ": ", 0), 0u) << message;
  // The parser's exception id is stripped; its human explanation stays.
  EXPECT_EQ(message.find("[json.exception"), std::string::npos) << message;
  EXPECT_NE(message.find("line 1"), std::string::npos) << message;
}

TEST(ParseJsonBody, TruncatedAndEmptyBodiesAreInvalidJson) {
  const std::vector<std::string> bodies = {"", "   ", "{", R"({"a":)", "[1,2", "nul", "{'a':1}", "{\"a\":1}}"};
  for (const std::string& body : bodies) {
    SCOPED_TRACE(body);
    const auto e = parse_error_of(body);
    EXPECT_EQ(e.status(), 400);
    EXPECT_EQ(e.code(), "invalid_json");
    EXPECT_EQ(std::string(e.what()).rfind("malformed JSON at byte ", 0), 0u) << e.what();
  }
}

TEST(ParseJsonBody, ANumberTooLargeForADoubleIsInvalidJson) {
  const auto e = parse_error_of(R"({"duration": 1e999})");
  EXPECT_EQ(e.status(), 400);
  EXPECT_EQ(e.code(), "invalid_json");
  EXPECT_EQ(std::string(e.what()).rfind("malformed JSON: ", 0), 0u) << e.what();
}

TEST(ParseJsonBody, InvalidUtf8InsideAStringIsInvalidJson) {
  const auto e = parse_error_of("{\"a\":\"\xff\"}");
  EXPECT_EQ(e.code(), "invalid_json");
}

// nlohmann's e.byte, which is 1-based ("x" -> "at byte 1"; daemon_api_test pins "at byte 37" for a ']'
// at offset 36), while the depth error reports find_excess_depth's 0-based offset (the 33rd '[' of
// 33 nested arrays, 1-based byte 33, is reported "at byte 32"). Both read "malformed JSON at byte N",
// so a client seeking to N lands on different characters depending on the error.
TEST(ParseJsonBody, DepthAndSyntaxErrorsCountBytesTheSameWay) {
  EXPECT_EQ(std::string(parse_error_of("x").what()).rfind("malformed JSON at byte 1: ", 0), 0u);  // 1-based
  const std::string deep = parse_error_of(nested(kMaxJsonDepth + 1)).what();
  EXPECT_EQ(deep.rfind("malformed JSON at byte " + std::to_string(kMaxJsonDepth + 1) + ": ", 0), 0u) << deep;
}

}  // namespace
}  // namespace qprio::server
