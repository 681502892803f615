// JsonReader through the body parsers: every malformed body is a 400 invalid_json naming the byte
// (1-based) and what is wrong there; the depth limit; invalid UTF-8 named by the member holding it; a
// byte-order mark; what may follow the top-level value; top-level values that are not objects, read whole; a
// reader opened while another is alive on the same thread.
#include <gtest/gtest.h>

#include <string>

#include "server/http/api_error.h"
#include "server/http/api_requests.h"
#include "server/http/body_buffer.h"
#include "server/http/json_depth.h"
#include "server/http/json_reader.h"

namespace qprio::server {
namespace {

std::string refusal(const std::string& body, const char* code = "invalid_json") {
  try {
    parse_cycle_body(body);
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 400) << body;
    EXPECT_EQ(e.code(), code) << body << ": " << e.what();
    return e.what();
  }
  ADD_FAILURE() << "accepted: " << body;
  return {};
}

TEST(JsonReader, SyntaxErrorsNameTheByteAndWhatIsThere) {
  // The ']' sits at offset 36: byte 37, counted from 1.
  EXPECT_EQ(refusal(R"({"cycle":"x","results":[{"test":"a",]})"), "malformed JSON at byte 37: unexpected ']'");
  EXPECT_EQ(refusal(R"({"cycle":"x")"), "malformed JSON at byte 13: unexpected end of input");
  EXPECT_EQ(refusal(R"({"cycle":"x","results":[1,2)"), "malformed JSON at byte 28: unexpected end of input");
  EXPECT_EQ(refusal(R"({"cycle":"x","results":[}]})"), "malformed JSON at byte 25: unexpected '}'");
  EXPECT_EQ(refusal(R"({"cycle" "x"})"), "malformed JSON at byte 10: unexpected '\"'");
  EXPECT_EQ(refusal(R"({"cycle":x})"), "malformed JSON at byte 10: unexpected 'x'");
  EXPECT_EQ(refusal(R"({"a":tru,"cycle":"c","results":[]})"), "malformed JSON at byte 6: invalid literal 'tru'");
  EXPECT_EQ(refusal(R"({"a":[nul],"cycle":"c","results":[]})"), "malformed JSON at byte 7: invalid literal 'nul'");
  EXPECT_EQ(refusal(R"({"a":01,"cycle":"c","results":[]})"), "malformed JSON at byte 6: invalid number '01'");
  EXPECT_EQ(refusal(R"({"a":-,"cycle":"c","results":[]})"), "malformed JSON at byte 6: invalid number '-'");
  EXPECT_EQ(refusal(R"({"cycle":"c","results":[{"test":"a","verdict":"passed","duration":1e999}]})"),
            "malformed JSON at byte 67: number overflow parsing '1e999'");
  // An exponent of more than 19 digits, leading zeros included, is more than simdjson reads, whatever the
  // mantissa.
  EXPECT_EQ(refusal(R"({"a":0e10000000000000000000,"cycle":"c","results":[]})"),
            "malformed JSON at byte 6: number overflow parsing '0e10000000000000000000'");
  EXPECT_EQ(refusal(R"({"a":3e00000000000000000000,"cycle":"c","results":[]})"),
            "malformed JSON at byte 6: number overflow parsing '3e00000000000000000000'");
  EXPECT_NO_THROW(parse_cycle_body(R"({"a":3e0000000000000000000,"cycle":"c","results":[]})"));
  EXPECT_NO_THROW(parse_cycle_body(R"({"a":0e9999999999999999999,"cycle":"c","results":[]})"));
  EXPECT_NO_THROW(parse_cycle_body(R"({"a":1e-400,"cycle":"c","results":[]})"));  // underflow reads as 0
  EXPECT_EQ(refusal(R"({"cycle":"a\x","results":[]})"),
            "malformed JSON at byte 10: invalid string: a bad escape or a lone surrogate");
  EXPECT_EQ(refusal(R"({"cycle":"\ud800","results":[]})"),
            "malformed JSON at byte 10: invalid string: a bad escape or a lone surrogate");
}

TEST(JsonReader, WhatFollowsAStringIsChecked) {
  // A string read without a copy is still consumed: the separator after it must be right.
  EXPECT_EQ(refusal(R"({"cycle":"c":1,"results":[]})"), "malformed JSON at byte 13: unexpected ':'");
  EXPECT_EQ(refusal(R"({"tests":["a","b":1],"cycle":"c","results":[]})"), "malformed JSON at byte 18: unexpected ':'");
  EXPECT_EQ(refusal(R"({"cycle":"c" "results":[]})"), "malformed JSON at byte 14: unexpected '\"'");
  // A NUL byte is no JSON whitespace.
  EXPECT_EQ(refusal(std::string(R"({"cycle":"c","results":[]})") + std::string(2, '\0')),
            "malformed JSON at byte 27: unexpected trailing content");
}

TEST(JsonReader, TheBodyMustBeOneValueAndNothingElse) {
  EXPECT_EQ(refusal(""), "malformed JSON at byte 1: unexpected end of input; expected a JSON value");
  EXPECT_EQ(refusal("  \n"), "malformed JSON at byte 4: unexpected end of input; expected a JSON value");
  EXPECT_EQ(refusal(R"({"cycle":"c","results":[]} x)"), "malformed JSON at byte 28: unexpected trailing content");
  EXPECT_EQ(refusal(R"({"cycle":"c","results":[]}})"), "malformed JSON at byte 27: unexpected trailing content");
  EXPECT_EQ(refusal(R"({"cycle":"c","results":[]} {})"), "malformed JSON at byte 28: unexpected trailing content");
  EXPECT_EQ(refusal("x"), "malformed JSON at byte 1: unexpected 'x'");
  EXPECT_EQ(refusal("[1,2"), "malformed JSON at byte 5: unexpected end of input");
  EXPECT_EQ(refusal("\"a\" 1"), "malformed JSON at byte 5: unexpected trailing content");
  // Valid JSON of another kind is a request that is not an object.
  for (const char* other : {"[]", "[1,{\"a\":[true]}]", "\"x\"", "1.5", "true", "null", " [ ] "}) {
    EXPECT_EQ(refusal(other, "invalid_request"), "the request body must be a JSON object") << other;
  }
  EXPECT_EQ(refusal("[1,tru]"), "malformed JSON at byte 4: invalid literal 'tru'");
}

TEST(JsonReader, ATopLevelLiteralWithOneMoreLetterOrDigitIsMalformed) {
  // simdjson alone reads "false3" as false (found by the prioritize_request fuzz target).
  for (const char* body : {"false3", "falsex", "false1", "falsee", "true3", "truex", "null3", "nullx"}) {
    EXPECT_EQ(refusal(body).rfind("malformed JSON at byte 1: ", 0), 0u) << body;
  }
  for (const char* body : {"false", "false ", "false\n", "true\t", "null\r\n"}) {
    EXPECT_EQ(refusal(body, "invalid_request"), "the request body must be a JSON object") << body;
  }
  // What follows a top-level number or literal is named where it starts.
  EXPECT_EQ(refusal("false]"), "malformed JSON at byte 6: unexpected trailing content");
  EXPECT_EQ(refusal("null]"), "malformed JSON at byte 5: unexpected trailing content");
  EXPECT_EQ(refusal("true 1"), "malformed JSON at byte 6: unexpected trailing content");
  EXPECT_EQ(refusal("1 2"), "malformed JSON at byte 3: unexpected trailing content");
  EXPECT_EQ(refusal("-1.5e3,"), "malformed JSON at byte 7: unexpected trailing content");
  EXPECT_EQ(refusal("1x"), "malformed JSON at byte 1: invalid number '1x'");
  // simdjson alone reads these as 4 (found by the prioritize_request fuzz target).
  EXPECT_EQ(refusal("4-"), "malformed JSON at byte 1: invalid number '4-'");
  EXPECT_EQ(refusal("4" + std::string(40, '\x1a') + "-"), "malformed JSON at byte 1: invalid number '4" +
                                                              std::string(39, '\x1a') + "'");
  EXPECT_EQ(refusal("\xef\xbb\xbf" "12.5e3x"), "malformed JSON at byte 4: invalid number '12.5e3x'");
  EXPECT_EQ(refusal("nul"), "malformed JSON at byte 1: invalid literal 'nul'");
}

TEST(JsonReader, NestingDeeperThanTheLimitIsRefusedAtTheFirstBracketBeyondIt) {
  const auto nested = [](std::size_t depth) { return std::string(depth, '[') + std::string(depth, ']'); };
  // The 33rd '[' at offset 32: byte 33.
  EXPECT_EQ(refusal(nested(kMaxJsonDepth + 1)), "malformed JSON at byte 33: nested deeper than 32 levels");
  EXPECT_EQ(refusal(nested(kMaxJsonDepth), "invalid_request"), "the request body must be a JSON object");
  // Inside the body: the member's value is depth 2, so 31 brackets fit and the 32nd, at offset 7 + 32, does not.
  const std::string fits = R"({"x":)" + nested(kMaxJsonDepth - 1) + R"(,"cycle":"c","results":[]})";
  EXPECT_NO_THROW(parse_cycle_body(fits));
  EXPECT_EQ(refusal(R"({"x":)" + nested(kMaxJsonDepth) + R"(,"cycle":"c","results":[]})"),
            "malformed JSON at byte 37: nested deeper than 32 levels");
  // A million unclosed brackets: refused at the limit, not read to the end.
  EXPECT_EQ(refusal(std::string(1'000'000, '[')), "malformed JSON at byte 33: nested deeper than 32 levels");
  EXPECT_EQ(refusal(R"({"cycle":"c","results":[{"test":"a","verdict":"passed","duration":1,"features":)" +
                    std::string(100000, '[') + "]}]}"),
            "malformed JSON at byte 109: nested deeper than 32 levels");
  // Brackets inside strings are text.
  EXPECT_NO_THROW(parse_cycle_body(R"({"cycle":")" + std::string(100, '[') + R"(","results":[]})"));
}

TEST(JsonReader, InvalidUtf8IsRefusedNamingTheMemberThatHoldsIt) {
  const std::string test = std::string(R"({"cycle":"c","results":[{"test":"ok"},{"verdict":"passed","test":"bad)") + "\xff" +
                           R"("}]})";
  EXPECT_EQ(refusal(test), "malformed JSON at byte " + std::to_string(test.find('\xff') + 1) +
                               ": invalid UTF-8 in results[1].test");
  const std::string key = std::string(R"({"cycle":"c","results":[{"te)") + "\xc3" + R"(st":1}]})";
  EXPECT_EQ(refusal(key), "malformed JSON at byte " + std::to_string(key.find('\xc3') + 1) +
                              ": invalid UTF-8 in a member name of results[0]");
  const std::string top = "\"caf\xc3\"";
  EXPECT_EQ(refusal(top), "malformed JSON at byte 5: invalid UTF-8 in the body");
  // Outside any string, or where the body does not read that far, only the byte is named.
  EXPECT_EQ(refusal("{\xff}"), "malformed JSON at byte 2: invalid UTF-8");
  EXPECT_EQ(refusal("{\"a\" 1, \"b\":\"\xff\"}"), "malformed JSON at byte 14: invalid UTF-8");
}

TEST(JsonReader, RawControlBytesAndUnterminatedStrings) {
  EXPECT_EQ(refusal("{\"cycle\":\"a\nb\",\"results\":[]}"),
            "malformed JSON at byte 12: raw control byte in a string (it must be escaped)");
  EXPECT_EQ(refusal(R"({"cycle":"c","results":[],"x":"open})"), "malformed JSON at byte 31: unterminated string");
}

TEST(JsonReader, AByteOrderMarkIsSkippedAndCountedInPositions) {
  const std::string bom = "\xef\xbb\xbf";
  EXPECT_EQ(parse_cycle_body(bom + R"({"cycle":"c","results":[]})").cycle, "c");
  EXPECT_EQ(refusal(bom + R"({"cycle":x})"), "malformed JSON at byte 13: unexpected 'x'");
}

TEST(JsonReader, ABodyWithItsPaddingIsReadInPlaceAsACopyWouldBeRead) {
  const std::string text = R"({"cycle":"c","results":[{"test":"a\u00e9","verdict":"failed","duration":2.5}],)"
                           R"("changed_files":["x"]})";
  BodyBuffer body;
  body.append(text.data(), text.size());
  const CycleRequest in_place = parse_cycle_body(body.view(), BodyBuffer::kPadding);
  const CycleRequest copied = parse_cycle_body(text);
  EXPECT_EQ(in_place.results[0].test, "a\xc3\xa9");
  EXPECT_EQ(in_place.results[0].test, copied.results[0].test);
  EXPECT_EQ(in_place.changed_files, copied.changed_files);
  BodyBuffer broken;
  const std::string bad = R"({"cycle":"c","results":[1,)";
  broken.append(bad.data(), bad.size());
  try {
    parse_cycle_body(broken.view(), BodyBuffer::kPadding);
    ADD_FAILURE() << "accepted";
  } catch (const ApiError& e) {
    EXPECT_STREQ(e.what(), "malformed JSON at byte 27: unexpected end of input");
  }
}

TEST(JsonReader, AReaderOpenedWhileAnotherIsAliveUsesBuffersOfItsOwn) {
  JsonReader outer(R"({"a":"outer"})");
  ondemand::object root = outer.root();
  std::string seen;
  outer.members(root, [&](std::string_view, ondemand::value& value) {
    EXPECT_EQ(parse_cycle_body(R"({"cycle":"inner","results":[]})").cycle, "inner");
    seen = std::string(outer.string(value));
  });
  outer.finish();
  EXPECT_EQ(seen, "outer");
}

TEST(JsonReader, TheSettingsBodyIsReadTheSameWay) {
  EXPECT_EQ(parse_settings_body(R"({"full_every":5})").full_every, 5u);
  try {
    parse_settings_body(R"({"zeta":1,"alpha":2,"zeta":3,"full_every":5})");
    ADD_FAILURE() << "accepted";
  } catch (const ApiError& e) {
    EXPECT_STREQ(e.what(), "unknown settings: alpha, zeta (known: full_every)");
  }
  try {
    parse_settings_body(R"({"full_every":5,})");
    ADD_FAILURE() << "accepted";
  } catch (const ApiError& e) {
    EXPECT_EQ(e.code(), "invalid_json");
  }
}

}  // namespace
}  // namespace qprio::server
