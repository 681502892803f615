// parse_cycle_body / parse_prioritize_body against a reference JSON parser (nlohmann, behind the same
// depth limit: parse_json_body) on seeded random bodies, valid ones in many spellings (whitespace,
// member order, unknown and repeated members, escapes, UTF-8, number forms) and broken ones (wrong
// types, bad escapes and bytes, overflow, depth, trailing text, single-byte mutations). A body the
// reference refuses is refused as invalid_json. A body it accepts is never invalid_json and reads as
// the reference's own writing of it (its dump: one spelling per value, members by name, a repeated
// member's last value) reads: the same request, or the same refusal (a quoted value may be spelled as
// written).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cstring>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "core/rl/rng.h"
#include "server/http/api_error.h"
#include "server/http/api_requests.h"
#include "server/http/json_input.h"

namespace qprio::server {
namespace {

struct Refusal {
  int status;
  std::string code;
  std::string message;
};

template <class Request>
using Outcome = std::variant<Request, Refusal>;

template <class F>
auto outcome_of(F&& f) -> Outcome<decltype(f())> {
  try {
    return f();
  } catch (const ApiError& e) {
    return Refusal{e.status(), e.code(), e.what()};
  }
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// A refusal's message up to the value it quotes ("..., got 0.5"): the reference writes values its own way.
std::string unquoted(const std::string& message) { return message.substr(0, message.find(", got ")); }

void expect_same_refusal(const Refusal& got, const Refusal& want, const std::string& body) {
  ASSERT_EQ(got.status, want.status) << body << "\n got: " << got.message << "\nwant: " << want.message;
  ASSERT_EQ(got.code, want.code) << body << "\n got: " << got.message << "\nwant: " << want.message;
  ASSERT_EQ(unquoted(got.message), unquoted(want.message)) << body;
}

void expect_same(const CycleRequest& g, const CycleRequest& w, const std::string& body) {
  ASSERT_EQ(g.cycle, w.cycle) << body;
  ASSERT_EQ(g.revision, w.revision) << body;
  ASSERT_EQ(g.changed_files, w.changed_files) << body;
  ASSERT_EQ(g.executed_order, w.executed_order) << body;
  ASSERT_EQ(g.results.size(), w.results.size()) << body;
  for (std::size_t i = 0; i < g.results.size(); ++i) {
    ASSERT_EQ(g.results[i].test, w.results[i].test) << body;
    ASSERT_EQ(g.results[i].verdict, w.results[i].verdict) << body;
    ASSERT_TRUE(same_bits(g.results[i].duration, w.results[i].duration)) << body;
    ASSERT_EQ(g.results[i].flaky, w.results[i].flaky) << body;
    ASSERT_EQ(g.results[i].file, w.results[i].file) << body;
    ASSERT_EQ(g.results[i].features, w.results[i].features) << body;
  }
}

void expect_same(const PrioritizeRequest& g, const PrioritizeRequest& w, const std::string& body) {
  ASSERT_EQ(g.tests, w.tests) << body;
  ASSERT_EQ(g.cycle, w.cycle) << body;
  ASSERT_EQ(g.time_budget.has_value(), w.time_budget.has_value()) << body;
  if (g.time_budget) {
    ASSERT_TRUE(same_bits(*g.time_budget, *w.time_budget)) << body;
  }
  ASSERT_EQ(g.shards, w.shards) << body;
  ASSERT_EQ(g.changed_files, w.changed_files) << body;
  ASSERT_EQ(g.subset, w.subset) << body;
}

// Reads `body` and checks it against the reference; true when the reference accepted the JSON.
template <class Request, class Parse>
bool check_against_reference(const std::string& body, Parse&& parse) {
  const Outcome<Request> got = outcome_of([&] { return parse(body); });
  std::optional<nlohmann::json> tree;
  try {
    tree = parse_json_body(body);
  } catch (const ApiError&) {
  }
  if (!tree) {
    const auto* refused = std::get_if<Refusal>(&got);
    EXPECT_TRUE(refused != nullptr && refused->code == "invalid_json") << "the reference refused the JSON: " << body;
    return false;
  }
  const std::string spelled = tree->dump();
  const Outcome<Request> want = outcome_of([&] { return parse(spelled); });
  if (const auto* r = std::get_if<Refusal>(&got)) {
    EXPECT_NE(r->code, "invalid_json") << body << "\n" << r->message;
    const auto* w = std::get_if<Refusal>(&want);
    EXPECT_TRUE(w != nullptr) << body << "\nrefused: " << r->message << "\nbut its dump is accepted: " << spelled;
    if (w) expect_same_refusal(*r, *w, body);
  } else {
    EXPECT_TRUE(std::holds_alternative<Request>(want)) << body << "\naccepted, but its dump is refused: "
                                                       << std::get<Refusal>(want).message;
    if (std::holds_alternative<Request>(want)) expect_same(std::get<Request>(got), std::get<Request>(want), body);
  }
  return true;
}

// Concatenation by append (GCC 12's -Wrestrict misfires on chains of operator+ with literals).
template <class... T>
std::string cat(const T&... parts) {
  std::string out;
  (out.append(parts), ...);
  return out;
}

// Pieces of JSON text: mostly ordinary, some of every unusual kind.
class BodyMaker {
 public:
  explicit BodyMaker(std::uint64_t seed) : rng_(seed) {}
  std::size_t below(std::size_t n) { return rng_.below(n); }
  template <class T>
  const T& pick(const std::vector<T>& v) { return v[below(v.size())]; }

  std::string ws() { return below(4) == 0 ? pick<std::string>({" ", "\n", "\t ", "\r\n  ", ""}) : ""; }
  std::string name() {
    if (below(3) != 0) return cat("\"org.example.module", std::to_string(below(5)), ".Test", std::to_string(below(40)), "\"");
    return pick<std::string>({"\"a\"", "\"\"", "\"\\\"q\\\"\"", "\"back\\\\slash\"", "\"sl\\/ash\"", "\"tab\\tnl\\n\"",
                              "\"\\u0041\"", "\"\\ud83d\\ude00\"", "\"\\ud83d\"", "\"caf\xc3\xa9\"", "\"\xe2\x82\xac\"",
                              "\"bad\xff\"", "\"bad\xc3\"", "\"ctl\x01\"", "\"esc\\x\"", "\"\\u00e9t\\u00e9\"", "5", "null",
                              "[\"a\"]", cat("\"", std::string(4097, 'x'), "\""), cat("\"", std::string(4096, 'y'), "\"")});
  }
  std::string number() {
    return pick<std::string>({"0", "1", "1.5", "12.25", "1e3", "1E-3", "2.5e+1", "-0", "-0.0", "-1", "01", "1.", ".5",
                              "1e999", "1e-400", "\"1\"", "1e7", "10000000.5", "1e13", "1e14", "3", "0.000001",
                              "12345678901234567890", "true", "null", "7.0", "2.000000000000000000001"});
  }
  std::string other_value(int depth = 0) {
    switch (below(depth > 2 ? 4 : 6)) {
      case 0: return number();
      case 1: return name();
      case 2: return pick<std::string>({"true", "false", "null", "tru", "nul"});
      case 3: return "\"x\"";
      case 4: return cat("[", ws(), below(2) ? cat(other_value(depth + 1), ",", other_value(depth + 1)) : "", "]");
      default: return cat("{", ws(), below(2) ? cat("\"k\":", other_value(depth + 1)) : "", "}");
    }
  }
  // Members joined into an object, shuffled, sometimes with a duplicate or a broken separator.
  std::string object(std::vector<std::string> members) {
    if (below(6) == 0) members.push_back(cat("\"extra\"", ws(), ":", ws(), other_value()));
    if (below(25) == 0 && !members.empty()) members.push_back(members[below(members.size())]);
    for (std::size_t i = members.size(); i > 1; --i) std::swap(members[i - 1], members[below(i)]);
    std::string out = cat("{", ws());
    for (std::size_t i = 0; i < members.size(); ++i) {
      if (i > 0) out += below(200) == 0 ? std::string(";") : cat(",", ws());
      out += members[i];
    }
    return cat(out, ws(), "}");
  }
  std::string member(const std::string& key, const std::string& value) { return cat("\"", key, "\"", ws(), ":", ws(), value); }

  std::string result() {
    std::vector<std::string> m;
    if (below(40) != 0) m.push_back(member("test", name()));
    if (below(40) != 0)
      m.push_back(member("verdict", below(8) ? pick<std::string>({"\"passed\"", "\"failed\"", "\"error\"", "\"skipped\""})
                                             : pick<std::string>({"\"PASSED\"", "\"pa\\u0073sed\"", "1", "null"})));
    if (below(40) != 0) m.push_back(member("duration", number()));
    if (below(4) == 0) m.push_back(member("flaky", pick<std::string>({"true", "false", "null", "\"yes\"", "1"})));
    if (below(5) == 0)
      m.push_back(member("features", pick<std::string>({"{\"loc\":12,\"cov\":0.5}", "{\"b\":1,\"a\":2,\"b\":3}", "{}", "null",
                                                        "[1]", "{\"x\":\"y\"}", "{\"\":1}", "{\"x\":1e400}", "{\"z\":-2.5}"})));
    return below(100) == 0 ? pick<std::string>({"1", "null", "[]"}) : object(m);
  }
  std::string cycle_body() {
    std::vector<std::string> m;
    if (below(30) != 0) m.push_back(member("cycle", pick<std::string>({"\"c1\"", "\"c2\"", "\"\"", "7", "null", "\"c\\u0001\"", "\"c\\n\""})));
    if (below(30) != 0) {
      std::string results = cat("[", ws());
      const std::size_t n = below(6);
      for (std::size_t i = 0; i < n; ++i) results += cat(i ? cat(",", ws()) : std::string(), result());
      m.push_back(member("results", below(50) ? cat(results, ws(), "]") : std::string("{}")));
    }
    if (below(4) == 0) m.push_back(member("revision", pick<std::string>({"\"abc123\"", "\"\"", "null", "5", "\"r\xc3\xa9v\""})));
    return finish(object(m));
  }
  std::string prioritize_body() {
    std::vector<std::string> m;
    if (below(30) != 0) {
      std::string tests = cat("[", ws());
      const std::size_t n = below(8);
      for (std::size_t i = 0; i < n; ++i) tests += cat(i ? cat(",", ws()) : std::string(), name());
      m.push_back(member("tests", below(50) ? cat(tests, ws(), "]") : std::string("\"a\"")));
    }
    if (below(3) == 0) m.push_back(member("cycle", pick<std::string>({"\"c9\"", "null", "\"\"", "3"})));
    if (below(3) == 0) m.push_back(member("time_budget", number()));
    if (below(3) == 0) m.push_back(member("shards", pick<std::string>({"1", "4", "2.0", "2.5", "0", "-1", "\"2\"", "null", "100000", "1e2"})));
    // The subset members: each one now and then, so most bodies still give at most one of the three subsets.
    if (below(8) == 0) m.push_back(member("time_share", pick<std::string>({"0.2", "1", "0", "1.5", "null", "\"0.2\"", "1e-3", "-0"})));
    if (below(8) == 0) m.push_back(member("confidence", pick<std::string>({"0.9", "1.0", "0", "2", "null", "true", "9e-1"})));
    if (below(6) == 0)
      m.push_back(member("confidence_cycles", pick<std::string>({"10", "50", "1000", "9", "1001", "20.0", "20.5", "null", "\"50\""})));
    if (below(6) == 0) m.push_back(member("full_every", pick<std::string>({"0", "5", "100000", "100001", "-1", "2.0", "null", "\"5\""})));
    if (below(6) == 0) m.push_back(member("full", pick<std::string>({"true", "false", "null", "1", "\"true\""})));
    if (below(6) == 0) m.push_back(member("full_reason", pick<std::string>({"\"QPRIO_FULL=1\"", "\"\"", "null", "5", "\"caf\xc3\xa9\"",
                                                                              "\"bad\xff\"", "\"\\u0041\""})));
    return finish(object(m));
  }
  // Sometimes a whole-body oddity: trailing text, a BOM, deep nesting, a top-level non-object, one byte changed.
  std::string finish(std::string body) {
    switch (below(40)) {
      case 0: return cat(body, " x");
      case 1: return cat("\xef\xbb\xbf", body);
      case 2: return cat("[", body, "]");
      case 3: return body.substr(0, body.size() / 2);
      case 4: return body.insert(1, cat("\"deep\":", std::string(40, '['), std::string(40, ']'), ","));
      case 5: return body.insert(1, cat("\"deep\":", std::string(31, '['), std::string(31, ']'), ","));
      case 6:
      case 7:
      case 8: {
        if (body.empty()) return body;
        const std::size_t at = below(body.size());
        const char bytes[] = {'"', '\\', ',', ':', '{', '}', '[', ']', '0', '-', 'e', ' ', '\x01', '\x80'};
        if (below(2)) body[at] = bytes[below(sizeof bytes)];
        else body.erase(at, 1);
        return body;
      }
      default: return body;
    }
  }

 private:
  rl::Rng rng_;
};

TEST(RequestBody, CycleBodiesReadAsTheReferenceReadsThem) {
  BodyMaker make(20261214);
  std::size_t valid = 0, accepted = 0;
  for (int k = 0; k < 6000; ++k) {
    const std::string body = make.cycle_body();
    valid += check_against_reference<CycleRequest>(body, [](const std::string& b) { return parse_cycle_body(b); }) ? 1 : 0;
    try {
      parse_cycle_body(body);
      ++accepted;
    } catch (const ApiError&) {
    }
  }
  // The generator covers all three outcomes: accepted, refused, malformed.
  EXPECT_GT(accepted, 200u) << accepted << " accepted, " << valid << " valid JSON";
  EXPECT_GT(valid, accepted + 1000) << accepted << " accepted, " << valid << " valid JSON";
  EXPECT_LT(valid, 5800u) << accepted << " accepted, " << valid << " valid JSON";
}

TEST(RequestBody, PrioritizeBodiesReadAsTheReferenceReadsThem) {
  BodyMaker make(20261215);
  std::size_t valid = 0, accepted = 0;
  for (int k = 0; k < 6000; ++k) {
    const std::string body = make.prioritize_body();
    valid += check_against_reference<PrioritizeRequest>(body, [](const std::string& b) { return parse_prioritize_body(b); })
                 ? 1
                 : 0;
    try {
      parse_prioritize_body(body);
      ++accepted;
    } catch (const ApiError&) {
    }
  }
  EXPECT_GT(accepted, 1000u) << accepted << " accepted, " << valid << " valid JSON";
  EXPECT_GT(valid, accepted + 500) << accepted << " accepted, " << valid << " valid JSON";
  EXPECT_LT(valid, 5800u) << accepted << " accepted, " << valid << " valid JSON";
}

TEST(RequestBody, OrdinaryBodiesAreRead) {
  const CycleRequest c = parse_cycle_body(R"({"cycle":"c1","results":[{"test":"a.B","verdict":"failed","duration":1.25},)"
                                          R"({"test":"a.C","verdict":"passed","duration":0,"flaky":true}]})");
  ASSERT_EQ(c.results.size(), 2u);
  EXPECT_EQ(c.results[1].test, "a.C");
  EXPECT_TRUE(c.results[1].flaky);
  const PrioritizeRequest p = parse_prioritize_body(R"({"tests":["a.B","a.C","a.B"],"cycle":"c2","time_budget":60,"shards":2})");
  EXPECT_EQ(p.tests, (std::vector<std::string>{"a.B", "a.C"}));
  EXPECT_EQ(p.shards, 2u);
  EXPECT_EQ(p.time_budget, 60.0);
}

}  // namespace
}  // namespace qprio::server
