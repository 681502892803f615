// JsonText writes the bytes nlohmann's dump() writes for the same values (members in name order):
// nesting, commas, empty containers, every scalar kind, escapes, UTF-8 and invalid UTF-8, and the
// double formatting (shortest round trip, integral values with ".0", non-finite as null).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "server/http/json_text.h"

namespace qprio::server {
namespace {

using nlohmann::json;

std::string dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

TEST(JsonText, NestedContainersAndScalarsAsNlohmannDumpsThem) {
  JsonText w;
  w.begin_object();
  w.key("a").begin_array().value(std::uint64_t{1}).value(std::int64_t{-2}).value(true).null().end_array();
  w.key("b").begin_object().end_object();
  w.key("c").begin_array().end_array();
  w.key("d").begin_array().begin_object().key("x").value("y").end_object().begin_array().end_array().end_array();
  w.key("e").value(std::optional<double>{});
  w.key("f").value(std::optional<std::string>{"z"});
  w.end_object();
  const json expected = {{"a", json::array({1, -2, true, nullptr})},
                         {"b", json::object()},
                         {"c", json::array()},
                         {"d", json::array({json{{"x", "y"}}, json::array()})},
                         {"e", nullptr},
                         {"f", "z"}};
  EXPECT_EQ(w.text(), dump(expected));
}

TEST(JsonText, StringsEscapeLikeNlohmannAndReplaceInvalidUtf8) {
  for (const std::string& text : {std::string("plain"), std::string("quote \" backslash \\ slash /"),
                                 std::string("\b\f\n\r\t\x01\x1f"), std::string("caf\xc3\xa9 \xe2\x82\xac"),
                                 std::string("bad \xff\xfe utf8"), std::string(), std::string("\0x", 2)}) {
    JsonText w;
    w.begin_array().value(text).end_array();
    EXPECT_EQ(w.text(), dump(json::array({text}))) << text;
  }
}

TEST(JsonText, DoublesFormatLikeNlohmannAndNonFiniteIsNull) {
  for (double x : {0.0, -0.0, 1.0, 0.1, 1.0 / 3.0, 2.5e-8, 1e300, 123456789.0, -7.25,
                   std::numeric_limits<double>::max(), std::numeric_limits<double>::denorm_min()}) {
    JsonText w;
    w.begin_array().value(x).end_array();
    EXPECT_EQ(w.text(), dump(json::array({x}))) << x;
  }
  JsonText w;
  w.begin_array().value(std::nan("")).value(std::numeric_limits<double>::infinity()).end_array();
  EXPECT_EQ(w.text(), "[null,null]");
}

TEST(JsonText, RawValuesTakeTheirPlaceAmongOthers) {
  JsonText w;
  w.begin_object().key("a").raw(R"({"k":[1,2]})").key("b").value(std::uint32_t{3}).end_object();
  EXPECT_EQ(w.text(), R"({"a":{"k":[1,2]},"b":3})");
  EXPECT_EQ(std::move(w).take(), R"({"a":{"k":[1,2]},"b":3})");
}

}  // namespace
}  // namespace qprio::server
