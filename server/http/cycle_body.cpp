// POST .../cycles: the body read into a CycleRequest (server/http/api_requests.h). A 100,000-test cycle
// is 8 MB of JSON: it is read forward once, each result straight into its TestResult, no tree.
#include <algorithm>
#include <unordered_set>

#include "server/http/api_error.h"
#include "server/http/api_requests.h"
#include "server/http/json_fields.h"
#include "server/service/validation.h"

namespace qprio::server {

namespace {

[[noreturn]] void reject(const std::string& message) { throw bad_request(message); }

// results[index].features, a non-null value: an object of finite numbers. As a JSON object holds it: by
// name (byte order), a repeated name's last value.
Refusal read_features(JsonReader& in, ondemand::value& value, std::size_t index, tcp::FeatureList& out) {
  const FieldName name("results", index, ".features");
  if (in.kind(value) != ondemand::json_type::object) {
    in.skip(value, 4);
    return name + " must be an object of numbers";
  }
  struct Feature {
    std::string name;
    std::optional<double> value;  // empty: not a number
  };
  std::vector<Feature> features;
  ondemand::object members = in.object(value, 4);
  in.members(members, [&](std::string_view key, ondemand::value& number) {
    Feature& f = features.emplace_back(Feature{std::string(key), std::nullopt});
    if (in.kind(number) == ondemand::json_type::number) {
      f.value = in.number(number);
    } else {
      in.skip(number, 5);
    }
  });
  std::stable_sort(features.begin(), features.end(), [](const Feature& a, const Feature& b) { return a.name < b.name; });
  // Of each run of equal names the last (in body order) stays.
  std::vector<Feature> distinct;
  distinct.reserve(features.size());
  for (std::size_t k = 0; k < features.size(); ++k)
    if (k + 1 == features.size() || features[k + 1].name != features[k].name) distinct.push_back(std::move(features[k]));
  if (distinct.size() > kMaxFeaturesPerResult) {
    return name + (" may hold at most " + std::to_string(kMaxFeaturesPerResult) + " entries");
  }
  out.clear();
  out.reserve(distinct.size());
  for (auto& f : distinct) {
    if (f.name.empty() || f.name.size() > kMaxFeatureNameBytes) {
      return name + (" names must be 1 to " + std::to_string(kMaxFeatureNameBytes) + " bytes of valid UTF-8");
    }
    if (!f.value) return name + ("." + f.name + " must be a finite number");
    out.emplace_back(std::move(f.name), *f.value);
  }
  return std::nullopt;
}

Refusal read_verdict(JsonReader& in, ondemand::value& value, std::size_t index, tcp::Verdict& out) {
  const FieldName name("results", index, ".verdict");
  const auto refusal = [&] { return name + " must be one of passed, failed, error, skipped"; };
  if (in.kind(value) != ondemand::json_type::string) {
    in.skip(value, 4);
    return refusal();
  }
  const auto parsed = tcp::parse_verdict(in.string(value));
  if (!parsed) return refusal();
  out = *parsed;
  return std::nullopt;
}

// results[index], in the order the members are checked: test, verdict and duration (each required),
// flaky, features, file (null: absent).
Refusal read_result(JsonReader& in, ondemand::value& item, std::size_t index, tcp::TestResult& result) {
  if (in.kind(item) != ondemand::json_type::object) {
    in.skip(item, 3);
    return FieldName("results", index) + " must be an object";
  }
  enum Member { test, verdict, duration, flaky, features, file, kMembers };
  MemberRefusals<kMembers> refused;
  bool given[kMembers] = {};
  ondemand::object members = in.object(item, 3);
  in.members(members, [&](std::string_view key, ondemand::value& value) {
    if (key == "test") {
      given[test] = true;
      refused.slot[test] = read_bounded_string(in, value, FieldName("results", index, ".test"), 4, kMaxTestNameBytes, result.test);
    } else if (key == "verdict") {
      given[verdict] = true;
      refused.slot[verdict] = read_verdict(in, value, index, result.verdict);
    } else if (key == "duration") {
      given[duration] = true;
      refused.slot[duration] =
          read_seconds(in, value, FieldName("results", index, ".duration"), 4, kMaxDurationSeconds, result.duration);
    } else if (key == "flaky") {
      result.flaky = false;
      refused.slot[flaky] =
          in.null(value) ? std::nullopt : read_boolean(in, value, FieldName("results", index, ".flaky"), 4, false, result.flaky);
    } else if (key == "features") {
      result.features.clear();
      refused.slot[features] = in.null(value) ? std::nullopt : read_features(in, value, index, result.features);
    } else if (key == "file") {
      result.file.clear();
      refused.slot[file] = in.null(value) ? std::nullopt
                                          : read_bounded_string(in, value, FieldName("results", index, ".file"), 4,
                                                                kMaxFilePathBytes, result.file);
    } else {
      in.skip(value, 4);
    }
  });
  static constexpr const char* kRequired[] = {".test", ".verdict", ".duration"};
  for (const Member m : {test, verdict, duration}) {
    if (!given[m]) return FieldName("results", index, kRequired[m]) + " is required";
    if (refused.slot[m]) return refused.slot[m];
  }
  return refused.first();
}

// results, a member of the body: at most kMaxResultsPerCycle results; the first bad one is refused.
Refusal read_results(JsonReader& in, ondemand::value& value, std::vector<tcp::TestResult>& results) {
  results.clear();
  if (in.kind(value) != ondemand::json_type::array) {
    in.skip(value, 2);
    return "results must be an array";
  }
  // Every result is an object, so the braces left bound their count: one allocation for the list.
  const std::string_view rest = in.rest();
  results.reserve(std::min<std::size_t>(static_cast<std::size_t>(std::count(rest.begin(), rest.end(), '{')),
                                        kMaxResultsPerCycle));
  ondemand::array items = in.array(value, 2);
  std::size_t count = 0;
  Refusal first;
  in.elements(items, [&](ondemand::value& item) {
    const std::size_t index = count++;
    if (index >= kMaxResultsPerCycle) return in.skip(item, 3);
    Refusal refused = read_result(in, item, index, results.emplace_back());
    if (refused && !first) first = std::move(refused);
  });
  if (count > kMaxResultsPerCycle) {
    return "results may hold at most " + std::to_string(kMaxResultsPerCycle) + " entries, got " + std::to_string(count);
  }
  return first;
}

// executed_order as written: its strings up to the first entry that is not one (noted by index).
struct ExecutedOrder {
  std::vector<std::string> tests;
  std::optional<std::size_t> not_a_string;
};

Refusal read_executed_order(JsonReader& in, ondemand::value& value, ExecutedOrder& out) {
  out = ExecutedOrder{};
  if (in.kind(value) != ondemand::json_type::array) {
    in.skip(value, 2);
    return "executed_order must be an array of test ids, in the order the tests ran";
  }
  ondemand::array entries = in.array(value, 2);
  std::size_t index = 0;
  in.elements(entries, [&](ondemand::value& entry) {
    const bool keep = !out.not_a_string && out.tests.size() <= kMaxResultsPerCycle;
    if (in.kind(entry) == ondemand::json_type::string && keep) {
      out.tests.emplace_back(in.string(entry));
    } else {
      if (in.kind(entry) != ondemand::json_type::string && !out.not_a_string) out.not_a_string = index;
      in.skip(entry, 3);
    }
    ++index;
  });
  return std::nullopt;
}

std::string executed_field(std::size_t index) { return FieldName("executed_order", index).str(); }

// The executed order checked against the results, entry by entry: each a string, the test of one of the
// results, none repeated. Entries beyond the results' count are not looked at: one of those before them
// is already unknown or repeated.
Refusal check_executed_order(ExecutedOrder& order, const std::vector<tcp::TestResult>& results) {
  const std::size_t looked_at = std::min(order.tests.size(), results.size() + 1);
  if (order.not_a_string && *order.not_a_string <= results.size()) {
    return executed_field(*order.not_a_string) + " must be a string";
  }
  std::unordered_set<std::string_view> tests, seen;
  tests.reserve(results.size());
  seen.reserve(looked_at);
  for (const auto& r : results) tests.insert(r.test);
  for (std::size_t k = 0; k < looked_at; ++k) {
    if (!tests.contains(order.tests[k])) return executed_field(k) + " is not the test of any of the results";
    if (!seen.insert(order.tests[k]).second) return executed_field(k) + " repeats a test listed earlier";
  }
  return std::nullopt;
}

}  // namespace

CycleRequest parse_cycle_body(std::string_view body, std::size_t padding) {
  JsonReader in(body, padding);
  ondemand::object root = in.root();
  CycleRequest request;
  ExecutedOrder executed;
  enum Member { cycle, results, revision, changed_files, executed_order, kMembers };
  MemberRefusals<kMembers> refused;
  bool given[kMembers] = {};
  in.members(root, [&](std::string_view key, ondemand::value& value) {
    if (key == "results") {
      given[results] = true;
      refused.slot[results] = read_results(in, value, request.results);
    } else if (key == "cycle") {
      given[cycle] = true;
      refused.slot[cycle] = read_cycle_id(in, value, "cycle", 2, request.cycle);
    } else if (key == "revision") {
      request.revision.reset();
      refused.slot[revision] =
          in.null(value) ? std::nullopt : read_bounded_string(in, value, "revision", 2, kMaxRevisionBytes, request.revision.emplace());
      if (refused.slot[revision]) request.revision.reset();
    } else if (key == "changed_files") {
      request.changed_files.clear();
      refused.slot[changed_files] = in.null(value) ? std::nullopt : read_changed_files(in, value, request.changed_files);
    } else if (key == "executed_order") {
      executed = ExecutedOrder{};
      given[executed_order] = !in.null(value);
      if (given[executed_order]) refused.slot[executed_order] = read_executed_order(in, value, executed);
    } else {
      in.skip(value, 2);
    }
  });
  in.finish();
  if (!given[cycle]) reject("cycle is required");
  if (refused.slot[cycle]) reject(*refused.slot[cycle]);
  if (!given[results]) reject("results is required");
  if (Refusal first = refused.first()) reject(*first);
  if (given[executed_order]) {
    if (Refusal wrong = check_executed_order(executed, request.results)) reject(*wrong);
    request.executed_order = std::move(executed.tests);
  }
  return request;
}

}  // namespace qprio::server
