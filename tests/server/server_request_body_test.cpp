// parse_cycle_body / parse_prioritize_body read well-formed bodies without a json tree; for every body they
// must give the same request, or the same refusal (status, code, message), as parse_json_body followed by
// parse_cycle_request / parse_prioritize_request. Checked on seeded random bodies: valid ones in many
// spellings (whitespace, member order, unknown members, escapes, UTF-8, number forms) and broken ones
// (duplicates, wrong types, bad escapes and bytes, overflow, depth, trailing text, single-byte mutations).
#include <gtest/gtest.h>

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
  bool operator==(const Refusal&) const = default;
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

void expect_same(const Outcome<CycleRequest>& got, const Outcome<CycleRequest>& want, const std::string& body) {
  ASSERT_EQ(got.index(), want.index()) << body;
  if (const auto* r = std::get_if<Refusal>(&want)) {
    const auto& g = std::get<Refusal>(got);
    ASSERT_EQ(g, *r) << body << "\n got: " << g.message << "\nwant: " << r->message;
    return;
  }
  const auto& g = std::get<CycleRequest>(got);
  const auto& w = std::get<CycleRequest>(want);
  ASSERT_EQ(g.cycle, w.cycle) << body;
  ASSERT_EQ(g.revision, w.revision) << body;
  ASSERT_EQ(g.content_hash, w.content_hash) << body;
  ASSERT_EQ(g.results.size(), w.results.size()) << body;
  for (std::size_t i = 0; i < g.results.size(); ++i) {
    ASSERT_EQ(g.results[i].test, w.results[i].test) << body;
    ASSERT_EQ(g.results[i].verdict, w.results[i].verdict) << body;
    ASSERT_TRUE(same_bits(g.results[i].duration, w.results[i].duration)) << body;
    ASSERT_EQ(g.results[i].flaky, w.results[i].flaky) << body;
    ASSERT_EQ(g.results[i].features, w.results[i].features) << body;
  }
}

void expect_same(const Outcome<PrioritizeRequest>& got, const Outcome<PrioritizeRequest>& want, const std::string& body) {
  ASSERT_EQ(got.index(), want.index()) << body;
  if (const auto* r = std::get_if<Refusal>(&want)) {
    const auto& g = std::get<Refusal>(got);
    ASSERT_EQ(g, *r) << body << "\n got: " << g.message << "\nwant: " << r->message;
    return;
  }
  const auto& g = std::get<PrioritizeRequest>(got);
  const auto& w = std::get<PrioritizeRequest>(want);
  ASSERT_EQ(g.tests, w.tests) << body;
  ASSERT_EQ(g.cycle, w.cycle) << body;
  ASSERT_EQ(g.time_budget.has_value(), w.time_budget.has_value()) << body;
  if (g.time_budget) {
    ASSERT_TRUE(same_bits(*g.time_budget, *w.time_budget)) << body;
  }
  ASSERT_EQ(g.shards, w.shards) << body;
  ASSERT_EQ(g.subset, w.subset) << body;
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

TEST(RequestBody, CycleBodiesGiveTheTreePathsRequestOrRefusal) {
  BodyMaker make(20261214);
  std::size_t scanned = 0, accepted = 0;
  for (int k = 0; k < 6000; ++k) {
    const std::string body = make.cycle_body();
    const auto want = outcome_of([&] { return parse_cycle_request(parse_json_body(body)); });
    accepted += want.index() == 0 ? 1 : 0;
    const auto got = outcome_of([&] { return parse_cycle_body(body); });
    expect_same(got, want, body);
    if (const auto fast = scan_cycle_body(body)) {
      ++scanned;
      expect_same(Outcome<CycleRequest>(*fast), want, body);  // the fast path never answers what the tree path refuses
    }
  }
  EXPECT_GT(scanned, 200u);  // the fast path does answer for ordinary bodies
  EXPECT_GT(scanned, accepted / 2) << accepted;
}

TEST(RequestBody, PrioritizeBodiesGiveTheTreePathsRequestOrRefusal) {
  BodyMaker make(20261215);
  std::size_t scanned = 0, accepted = 0;
  for (int k = 0; k < 6000; ++k) {
    const std::string body = make.prioritize_body();
    const auto want = outcome_of([&] { return parse_prioritize_request(parse_json_body(body)); });
    accepted += want.index() == 0 ? 1 : 0;
    const auto got = outcome_of([&] { return parse_prioritize_body(body); });
    expect_same(got, want, body);
    if (const auto fast = scan_prioritize_body(body)) {
      ++scanned;
      expect_same(Outcome<PrioritizeRequest>(*fast), want, body);
    }
  }
  EXPECT_GT(scanned, 500u);
  EXPECT_GT(scanned, accepted / 2) << accepted;
}

TEST(RequestBody, OrdinaryBodiesTakeTheFastPath) {
  EXPECT_TRUE(scan_cycle_body(R"({"cycle":"c1","results":[{"test":"a.B","verdict":"failed","duration":1.25},)"
                              R"({"test":"a.C","verdict":"passed","duration":0,"flaky":true}]})"));
  EXPECT_TRUE(scan_prioritize_body(R"({"tests":["a.B","a.C","a.B"],"cycle":"c2","time_budget":60,"shards":2})"));
  EXPECT_TRUE(scan_prioritize_body(R"({"tests":["a.B"],"confidence":0.9,"confidence_cycles":20,"full_every":5,"full":true,)"
                                   R"("full_reason":"QPRIO_FULL=1"})"));
  EXPECT_EQ(scan_prioritize_body(R"({"tests":["a.B","a.C","a.B"]})")->tests, (std::vector<std::string>{"a.B", "a.C"}));
}

}  // namespace
}  // namespace qprio::server
