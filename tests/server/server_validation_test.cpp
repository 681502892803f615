// Input rules: project names, UTF-8 well-formedness and its valid prefix, test names, cycle ids,
// require_project_name's ServiceError; ServiceError kinds as the HTTP layer answers them; error bodies.
#include <gtest/gtest.h>

#include <string>

#include "server/http/api_error.h"
#include "server/service/service_error.h"
#include "server/service/validation.h"

namespace qprio::server {
namespace {

TEST(ValidProjectName, AcceptsTheDocumentedAlphabet) {
  EXPECT_TRUE(valid_project_name("a"));
  EXPECT_TRUE(valid_project_name("Z"));
  EXPECT_TRUE(valid_project_name("0"));
  EXPECT_TRUE(valid_project_name("my-project_1.2"));
  EXPECT_TRUE(valid_project_name("a-"));
  EXPECT_TRUE(valid_project_name("a."));
  EXPECT_TRUE(valid_project_name(std::string(128, 'x')));
}

TEST(ValidProjectName, RefusesEmptyTooLongAndBadCharacters) {
  EXPECT_FALSE(valid_project_name(""));
  EXPECT_FALSE(valid_project_name(std::string(129, 'x')));
  EXPECT_FALSE(valid_project_name("-a"));
  EXPECT_FALSE(valid_project_name(".a"));
  EXPECT_FALSE(valid_project_name("_a"));
  EXPECT_FALSE(valid_project_name(".."));
  EXPECT_FALSE(valid_project_name("a b"));
  EXPECT_FALSE(valid_project_name("a/b"));
  EXPECT_FALSE(valid_project_name("a%2fb"));
  EXPECT_FALSE(valid_project_name("caf\xc3\xa9"));
  EXPECT_FALSE(valid_project_name(std::string("a\0b", 3)));
  EXPECT_FALSE(valid_project_name("a\n"));
}

TEST(ValidUtf8, AcceptsAsciiAndWellFormedSequences) {
  EXPECT_TRUE(valid_utf8(""));
  EXPECT_TRUE(valid_utf8("plain ascii"));
  EXPECT_TRUE(valid_utf8(std::string("nul\0inside", 10)));
  EXPECT_TRUE(valid_utf8("\xc2\x80"));          // U+0080
  EXPECT_TRUE(valid_utf8("\xdf\xbf"));          // U+07FF
  EXPECT_TRUE(valid_utf8("\xe0\xa0\x80"));      // U+0800
  EXPECT_TRUE(valid_utf8("\xed\x9f\xbf"));      // U+D7FF
  EXPECT_TRUE(valid_utf8("\xee\x80\x80"));      // U+E000
  EXPECT_TRUE(valid_utf8("\xef\xbf\xbf"));      // U+FFFF
  EXPECT_TRUE(valid_utf8("\xf0\x90\x80\x80"));  // U+10000
  EXPECT_TRUE(valid_utf8("\xf4\x8f\xbf\xbf"));  // U+10FFFF
  EXPECT_TRUE(valid_utf8("\xe2\x82\xac and \xf0\x9f\x98\x80"));
}

TEST(ValidUtf8, RefusesOverlongsSurrogatesAndOutOfRange) {
  EXPECT_FALSE(valid_utf8("\xc0\x80"));          // overlong NUL
  EXPECT_FALSE(valid_utf8("\xc1\xbf"));          // overlong
  EXPECT_FALSE(valid_utf8("\xe0\x9f\xbf"));      // overlong 3-byte
  EXPECT_FALSE(valid_utf8("\xf0\x8f\xbf\xbf"));  // overlong 4-byte
  EXPECT_FALSE(valid_utf8("\xed\xa0\x80"));      // U+D800
  EXPECT_FALSE(valid_utf8("\xed\xbf\xbf"));      // U+DFFF
  EXPECT_FALSE(valid_utf8("\xf4\x90\x80\x80"));  // U+110000
  EXPECT_FALSE(valid_utf8("\xf5\x80\x80\x80"));
  EXPECT_FALSE(valid_utf8("\xff"));
  EXPECT_FALSE(valid_utf8("\xfe"));
}

TEST(ValidUtf8, RefusesTruncatedAndBrokenSequences) {
  EXPECT_FALSE(valid_utf8("\x80"));            // lone continuation
  EXPECT_FALSE(valid_utf8("\xc3"));            // truncated at the end
  EXPECT_FALSE(valid_utf8("abc\xe2\x82"));     // truncated 3-byte
  EXPECT_FALSE(valid_utf8("\xf0\x9f\x98"));    // truncated 4-byte
  EXPECT_FALSE(valid_utf8("\xc3(x"));          // bad continuation
  EXPECT_FALSE(valid_utf8("\xe2\x28\xa1"));    // bad second byte
  EXPECT_FALSE(valid_utf8("\xe2\x82\x28"));    // bad third byte
  EXPECT_FALSE(valid_utf8("\xf0\x9f\x98\x28"));  // bad fourth byte
}

TEST(ValidTestName, IsOneTo4096BytesOfUtf8) {
  EXPECT_TRUE(valid_test_name("a"));
  EXPECT_TRUE(valid_test_name("pkg.Class#method[param with spaces]"));
  EXPECT_TRUE(valid_test_name(std::string(kMaxTestNameBytes, 'x')));
  EXPECT_TRUE(valid_test_name("tab\tand\nnewline are allowed"));
  EXPECT_FALSE(valid_test_name(""));
  EXPECT_FALSE(valid_test_name(std::string(kMaxTestNameBytes + 1, 'x')));
  EXPECT_FALSE(valid_test_name("bad\xff"));
}

TEST(ValidCycleId, IsOneTo256BytesOfUtf8WithoutControlCharacters) {
  EXPECT_TRUE(valid_cycle_id("c1"));
  EXPECT_TRUE(valid_cycle_id("refs/heads/main#42 build"));
  EXPECT_TRUE(valid_cycle_id("caf\xc3\xa9"));
  EXPECT_TRUE(valid_cycle_id(std::string(kMaxCycleIdBytes, 'x')));
  EXPECT_FALSE(valid_cycle_id(""));
  EXPECT_FALSE(valid_cycle_id(std::string(kMaxCycleIdBytes + 1, 'x')));
  EXPECT_FALSE(valid_cycle_id("a\tb"));
  EXPECT_FALSE(valid_cycle_id("a\nb"));
  EXPECT_FALSE(valid_cycle_id(std::string("a\0b", 3)));
  EXPECT_FALSE(valid_cycle_id("a\x1f"));
  EXPECT_FALSE(valid_cycle_id("a\x7f"));
  EXPECT_FALSE(valid_cycle_id("bad\xc3"));
}

TEST(RequireProjectName, PassesAValidName) { EXPECT_NO_THROW(require_project_name("alpha")); }

TEST(RequireProjectName, InvalidNameThrowsInvalidProjectAnsweredAs400) {
  try {
    require_project_name("not valid");
    FAIL() << "expected a ServiceError";
  } catch (const ServiceError& e) {
    EXPECT_EQ(e.kind(), ServiceErrorKind::invalid_project);
    EXPECT_EQ(e.field(), "project");
    EXPECT_NE(std::string(e.what()).find("project name"), std::string::npos) << e.what();
    const ApiError answer = api_error_of(e);
    EXPECT_EQ(answer.status(), 400);
    EXPECT_EQ(answer.code(), "invalid_project");
    EXPECT_STREQ(answer.what(), e.what());
  }
}

TEST(ServiceErrorAnswer, EachKindHasItsStatusAndCode) {
  const struct {
    ServiceErrorKind kind;
    int status;
    const char* code;
  } kinds[] = {{ServiceErrorKind::invalid_request, 400, "invalid_request"},
               {ServiceErrorKind::invalid_project, 400, "invalid_project"},
               {ServiceErrorKind::project_not_found, 404, "project_not_found"},
               {ServiceErrorKind::cycle_not_found, 404, "cycle_not_found"},
               {ServiceErrorKind::test_not_found, 404, "test_not_found"},
               {ServiceErrorKind::cycle_conflict, 409, "cycle_conflict"}};
  for (const auto& k : kinds) {
    const ApiError answer = api_error_of(ServiceError(k.kind, "f", "the message"));
    EXPECT_EQ(answer.status(), k.status) << k.code;
    EXPECT_EQ(answer.code(), k.code);
    EXPECT_STREQ(answer.what(), "the message");
  }
  EXPECT_EQ(project_not_found("p").kind(), ServiceErrorKind::project_not_found);
  EXPECT_STREQ(project_not_found("p").what(), "no project named 'p'");
  EXPECT_EQ(invalid_field("cycle", "cycle must be a string").field(), "cycle");
}

TEST(Utf8ValidPrefix, EndsAtTheFirstByteOfAnIllFormedSequence) {
  EXPECT_EQ(utf8_valid_prefix("plain"), 5u);
  EXPECT_EQ(utf8_valid_prefix(""), 0u);
  EXPECT_EQ(utf8_valid_prefix("ab\xff" "cd"), 2u);
  EXPECT_EQ(utf8_valid_prefix("caf\xc3\xa9 \xc3"), 6u);  // a truncated sequence at the end
  EXPECT_EQ(utf8_valid_prefix("\xed\xa0\x80"), 0u);     // a surrogate
  EXPECT_EQ(utf8_valid_prefix("\xe2\x82\xac\xf0\x9f\x98\x80"), 7u);
}

TEST(ApiErrorBody, HasTheCodeAndMessageShape) {
  EXPECT_EQ(error_body("invalid_json", "bad"), R"({"error":{"code":"invalid_json","message":"bad"}})");
}

TEST(ApiErrorBody, ReplacesInvalidUtf8InTheMessageInsteadOfThrowing) {
  std::string body;
  EXPECT_NO_THROW(body = error_body("invalid_request", "name \xff\xfe is bad"));
  EXPECT_TRUE(valid_utf8(body)) << body;
  EXPECT_NE(body.find("invalid_request"), std::string::npos);
}

TEST(BadRequest, IsA400InvalidRequest) {
  const ApiError e = bad_request("x is required");
  EXPECT_EQ(e.status(), 400);
  EXPECT_EQ(e.code(), "invalid_request");
  EXPECT_STREQ(e.what(), "x is required");
}

}  // namespace
}  // namespace qprio::server
