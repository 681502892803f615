// POST .../prioritize: the body read into a PrioritizeRequest (server/http/api_requests.h). The tests
// of a 100,000-test call are copied from the body into the request's one buffer of names (NameList), no
// allocation per name, the later duplicates dropped on the way.
#include <algorithm>

#include "core/tcp/shards.h"
#include "core/util/name_index.h"
#include "server/http/api_error.h"
#include "server/http/api_requests.h"
#include "server/http/json_fields.h"
#include "server/http/subset_request.h"
#include "server/service/validation.h"

namespace qprio::server {

namespace {

// tests, a member of the body: at most kMaxPrioritizeTests names, distinct in first-seen order.
Refusal read_tests(JsonReader& in, ondemand::value& value, util::NameList& tests) {
  tests = util::NameList();
  if (in.kind(value) != ondemand::json_type::array) {
    in.skip(value, 2);
    return "tests must be an array of test names";
  }
  // Room for every name in the index at once: each name takes two of the quotes left in the body (the few
  // other strings only make the bound loose), so it never rehashes 100,000 names. The list itself grows
  // by doubling: one exact 3 MB block per request, on a new worker thread each time, stayed resident in
  // the threads' malloc arenas (steady RSS 66 -> 180 MiB after 20 such requests, scale_bench).
  const std::string_view rest = in.rest();
  const std::size_t bound =
      std::min<std::size_t>(static_cast<std::size_t>(std::count(rest.begin(), rest.end(), '"')) / 2, kMaxPrioritizeTests);
  ondemand::array names = in.array(value, 2);
  util::NameIndex distinct(bound, [&](std::uint32_t k) -> std::string_view { return tests[k]; });
  std::size_t count = 0;
  Refusal first;
  in.elements(names, [&](ondemand::value& name) {
    const FieldName field("tests", count++);
    std::string_view text;
    Refusal refused = read_bounded_string(in, name, field, 3, kMaxTestNameBytes, text);
    if (refused) {
      if (!first) first = std::move(refused);
    } else if (count <= kMaxPrioritizeTests &&
               distinct.find_or_add(text, static_cast<std::uint32_t>(tests.size())) == tests.size()) {
      tests.push_back(text);
    }
  });
  if (count > kMaxPrioritizeTests) return "tests may hold at most " + std::to_string(kMaxPrioritizeTests) + " names";
  return first;
}

}  // namespace

PrioritizeRequest parse_prioritize_body(std::string_view body, std::size_t padding) {
  JsonReader in(body, padding);
  ondemand::object root = in.root();
  PrioritizeRequest request;
  // The members in the order their refusals are answered; the subset members follow.
  enum Member { tests, cycle, time_budget, shards, changed_files, kMembers };
  MemberRefusals<kMembers + kSubsetMembers> refused;
  bool given_tests = false;
  in.members(root, [&](std::string_view key, ondemand::value& value) {
    if (key == "tests") {
      given_tests = true;
      refused.slot[tests] = read_tests(in, value, request.tests);
    } else if (key == "cycle") {
      request.cycle.reset();
      refused.slot[cycle] = in.null(value) ? std::nullopt : read_cycle_id(in, value, "cycle", 2, request.cycle.emplace());
      if (refused.slot[cycle]) request.cycle.reset();
    } else if (key == "time_budget") {
      request.time_budget.reset();
      refused.slot[time_budget] = in.null(value) ? std::nullopt
                                                 : read_seconds(in, value, "time_budget", 2, kMaxTimeBudgetSeconds,
                                                                request.time_budget.emplace());
      if (refused.slot[time_budget]) request.time_budget.reset();
    } else if (key == "shards") {
      request.shards.reset();
      refused.slot[shards].reset();
      if (std::uint64_t n = 0; !in.null(value)) {
        refused.slot[shards] = read_integer(in, value, "shards", 2, 1, tcp::kMaxShards, n);
        if (!refused.slot[shards]) request.shards = static_cast<std::size_t>(n);
      }
    } else if (key == "changed_files") {
      request.changed_files.clear();
      refused.slot[changed_files] = in.null(value) ? std::nullopt : read_changed_files(in, value, request.changed_files);
    } else if (const std::size_t member = subset_member_index(key); member < kSubsetMembers) {
      refused.slot[kMembers + member] = read_subset_member(in, member, value, request.subset);
    } else {
      in.skip(value, 2);
    }
  });
  in.finish();
  if (!given_tests) throw bad_request("tests is required");
  if (Refusal first = refused.first()) throw bad_request(*first);
  check_single_subset(request.time_budget, request.subset);
  return request;
}

}  // namespace qprio::server
