#include "server/api_requests.h"

#include <charconv>
#include <cmath>
#include <cstring>
#include <unordered_set>

#include "core/tcp/shards.h"
#include "core/util/fnv1a.h"
#include "server/api_error.h"
#include "server/validation.h"

namespace qprio::server {

namespace {

using nlohmann::json;

[[noreturn]] void reject(const std::string& message) { throw bad_request(message); }

const json& require_object(const json& body, const char* what) {
  if (!body.is_object()) reject(std::string(what) + " must be a JSON object");
  return body;
}

std::string require_cycle_id(const json& value, const std::string& field) {
  if (!value.is_string()) reject(field + " must be a string");
  const auto& id = value.get_ref<const std::string&>();
  if (!valid_cycle_id(id)) {
    reject(field + " must be 1 to " + std::to_string(kMaxCycleIdBytes) +
           " bytes of valid UTF-8 without control characters");
  }
  return id;
}

double require_seconds(const json& value, const std::string& field, double max) {
  if (!value.is_number()) reject(field + " must be a number of seconds");
  const double seconds = value.get<double>();
  if (!std::isfinite(seconds) || seconds < 0) reject(field + " must be finite and >= 0");
  if (seconds > max) {
    char bound[32];
    std::snprintf(bound, sizeof bound, "%g", max);
    reject(field + " must be at most " + bound + " seconds");
  }
  return seconds;
}

void require_test_name(const json& value, const std::string& field) {
  if (!value.is_string()) reject(field + " must be a string");
  if (!valid_test_name(value.get_ref<const std::string&>())) {
    reject(field + " must be 1 to " + std::to_string(kMaxTestNameBytes) + " bytes of valid UTF-8");
  }
}

bool is_valid_test_name(const json& value) {
  return value.is_string() && valid_test_name(value.get_ref<const std::string&>());
}

bool is_valid_seconds(const json& value, double max) {
  if (!value.is_number()) return false;
  const double seconds = value.get<double>();
  return std::isfinite(seconds) && seconds >= 0 && seconds <= max;
}

// An integer in 1..kMaxShards (2.0 counts as 2; 2.5, "2" and -1 are refused).
std::size_t require_shards(const json& value) {
  const auto refuse = [&] {
    reject("shards must be an integer in 1.." + std::to_string(tcp::kMaxShards) + ", got " +
           value.dump(-1, ' ', false, json::error_handler_t::replace));
  };
  double n = 0.0;
  if (value.is_number_unsigned()) {
    const auto u = value.get<std::uint64_t>();
    if (u > tcp::kMaxShards) refuse();
    n = static_cast<double>(u);
  } else if (value.is_number_float()) {
    n = value.get<double>();
    if (!std::isfinite(n) || n != std::floor(n)) refuse();
  } else {
    refuse();  // negative integers, strings, booleans, ...
  }
  if (n < 1 || n > static_cast<double>(tcp::kMaxShards)) refuse();
  return static_cast<std::size_t>(n);
}

tcp::TestResult parse_result(const json& item, std::size_t index) {
  // The field's name is built only for a message: a 100,000-test body would otherwise build 300,000.
  auto at = [index](std::string_view member = {}) {
    return std::string("results[").append(std::to_string(index)).append("]").append(member);
  };
  if (!item.is_object()) reject(at() + " must be an object");
  tcp::TestResult result;
  const auto test = item.find("test");
  if (test == item.end()) reject(at(".test") + " is required");
  if (!is_valid_test_name(*test)) require_test_name(*test, at(".test"));  // throws, naming the field
  result.test = test->get<std::string>();

  const auto verdict = item.find("verdict");
  if (verdict == item.end()) reject(at(".verdict") + " is required");
  if (!verdict->is_string()) reject(at(".verdict") + " must be one of passed, failed, error, skipped");
  const auto parsed = tcp::parse_verdict(verdict->get_ref<const std::string&>());
  if (!parsed) reject(at(".verdict") + " must be one of passed, failed, error, skipped");
  result.verdict = *parsed;

  const auto duration = item.find("duration");
  if (duration == item.end()) reject(at(".duration") + " is required");
  result.duration = is_valid_seconds(*duration, kMaxDurationSeconds) ? duration->get<double>()
                                                                     : require_seconds(*duration, at(".duration"), kMaxDurationSeconds);

  if (const auto flaky = item.find("flaky"); flaky != item.end() && !flaky->is_null()) {
    if (!flaky->is_boolean()) reject(at(".flaky") + " must be a boolean");
    result.flaky = flaky->get<bool>();
  }

  if (const auto features = item.find("features"); features != item.end() && !features->is_null()) {
    if (!features->is_object()) reject(at(".features") + " must be an object of numbers");
    if (features->size() > kMaxFeaturesPerResult) {
      reject(at(".features") + " may hold at most " + std::to_string(kMaxFeaturesPerResult) + " entries");
    }
    result.features.reserve(features->size());
    for (const auto& [name, value] : features->items()) {
      if (name.empty() || name.size() > kMaxFeatureNameBytes || !valid_utf8(name)) {
        reject(at(".features") + " names must be 1 to " + std::to_string(kMaxFeatureNameBytes) +
               " bytes of valid UTF-8");
      }
      if (!value.is_number() || !std::isfinite(value.get<double>())) {
        reject(at(".features.") + name + " must be a finite number");
      }
      result.features.emplace_back(name, value.get<double>());
    }
  }
  return result;
}

std::optional<std::string> param(const httplib::Params& params, const char* key) {
  const auto range = params.equal_range(key);
  if (range.first == range.second) return std::nullopt;
  if (std::next(range.first) != range.second) reject(std::string(key) + " may be given only once");
  return range.first->second;
}

std::size_t parse_count(const std::string& text, const char* field, std::size_t min, std::size_t max) {
  std::size_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || value < min || value > max) {
    reject(std::string(field) + " must be an integer in " + std::to_string(min) + ".." + std::to_string(max) +
           ", got '" + text + "'");
  }
  return value;
}

// A plain decimal number (from_chars: no blanks, no hex, no sign games), the same bound as in bodies.
double parse_seconds_text(const std::string& text, const char* field, double max) {
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value, std::chars_format::general);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || !std::isfinite(value) || value < 0 ||
      value > max) {
    char bound[32];
    std::snprintf(bound, sizeof bound, "%g", max);
    reject(std::string(field) + " must be a finite number of seconds in 0.." + bound + ", got '" + text + "'");
  }
  return value;
}

constexpr std::uint64_t kFlakyMark = ~std::uint64_t{0};
static_assert(kMaxTestNameBytes < kFlakyMark);

// FNV-1a, 64 bits, over a length-prefixed canonical encoding.
struct Fnv {
  util::Fnv1a64 hash;
  std::uint64_t h() const { return hash.value(); }
  void bytes(const void* data, std::size_t n) { hash.add(data, n); }
  void u64(std::uint64_t v) { bytes(&v, sizeof v); }
  void str(const std::string& s) {
    u64(s.size());
    bytes(s.data(), s.size());
  }
  void real(double d) {
    if (d == 0.0) d = 0.0;  // -0 and +0 are the same duration
    std::uint64_t bits;
    std::memcpy(&bits, &d, sizeof bits);
    u64(bits);
  }
};

}  // namespace

std::string content_hash(const std::string& cycle, const std::vector<tcp::TestResult>& results,
                         const std::optional<std::string>& revision) {
  // Two independent FNV streams give 128 bits: collisions between honest retries are out of reach.
  Fnv a{util::Fnv1a64(util::Fnv1a64::kOffsetBasis)};
  Fnv b{util::Fnv1a64(0x84222325cbf29ce4ULL)};
  auto feed = [&](auto&& fn) {
    fn(a);
    fn(b);
  };
  feed([&](Fnv& f) { f.str(cycle); f.u64(results.size()); });
  for (const auto& r : results) {
    feed([&](Fnv& f) {
      f.str(r.test);
      f.u64(static_cast<std::uint64_t>(r.verdict));
      f.real(r.duration);
      f.u64(r.features.size());
      for (const auto& [name, value] : r.features) {
        f.str(name);
        f.real(value);
      }
      // Fed only when set, so the hashes of cycles posted before the field existed are unchanged and
      // their retries still answer 200. No test name is this long, so the mark cannot read as the
      // next result's length prefix.
      if (r.flaky) f.u64(kFlakyMark);
    });
  }
  // After the counted results nothing else is fed, so the mark cannot be read as part of one.
  if (revision) feed([&](Fnv& f) { f.u64(kFlakyMark - 1); f.str(*revision); });
  char out[33];
  std::snprintf(out, sizeof out, "%016llx%016llx", static_cast<unsigned long long>(a.h()),
                static_cast<unsigned long long>(b.h()));
  return out;
}

CycleRequest parse_cycle_request(const json& body) {
  require_object(body, "the request body");
  CycleRequest request;
  const auto cycle = body.find("cycle");
  if (cycle == body.end()) reject("cycle is required");
  request.cycle = require_cycle_id(*cycle, "cycle");
  const auto results = body.find("results");
  if (results == body.end()) reject("results is required");
  if (!results->is_array()) reject("results must be an array");
  if (results->size() > kMaxResultsPerCycle) {
    reject("results may hold at most " + std::to_string(kMaxResultsPerCycle) + " entries, got " +
           std::to_string(results->size()));
  }
  request.results.reserve(results->size());
  std::size_t index = 0;
  for (const auto& item : *results) request.results.push_back(parse_result(item, index++));
  if (const auto revision = body.find("revision"); revision != body.end() && !revision->is_null()) {
    if (!revision->is_string()) reject("revision must be a string");
    const auto& text = revision->get_ref<const std::string&>();
    if (text.empty() || text.size() > kMaxRevisionBytes || !valid_utf8(text)) {
      reject("revision must be 1 to " + std::to_string(kMaxRevisionBytes) + " bytes of valid UTF-8");
    }
    request.revision = text;
  }
  request.content_hash = content_hash(request.cycle, request.results, request.revision);
  return request;
}

PrioritizeRequest parse_prioritize_request(const json& body) {
  require_object(body, "the request body");
  PrioritizeRequest request;
  const auto tests = body.find("tests");
  if (tests == body.end()) reject("tests is required");
  if (!tests->is_array()) reject("tests must be an array of test names");
  if (tests->size() > kMaxPrioritizeTests) {
    reject("tests may hold at most " + std::to_string(kMaxPrioritizeTests) + " names");
  }
  request.tests.reserve(tests->size());
  std::unordered_set<std::string_view> seen;
  seen.reserve(tests->size());
  std::size_t index = 0;
  for (const auto& name : *tests) {
    if (!is_valid_test_name(name)) require_test_name(name, std::string("tests[").append(std::to_string(index)).append("]"));
    ++index;
    const auto& text = name.get_ref<const std::string&>();
    if (seen.insert(text).second) request.tests.push_back(text);
  }
  if (const auto cycle = body.find("cycle"); cycle != body.end() && !cycle->is_null()) {
    request.cycle = require_cycle_id(*cycle, "cycle");
  }
  if (const auto budget = body.find("time_budget"); budget != body.end() && !budget->is_null()) {
    request.time_budget = require_seconds(*budget, "time_budget", kMaxTimeBudgetSeconds);
  }
  if (const auto shards = body.find("shards"); shards != body.end() && !shards->is_null()) {
    request.shards = require_shards(*shards);
  }
  return request;
}

PrioritizeQuery parse_prioritize_query(const httplib::Params& params) {
  PrioritizeQuery query;
  if (auto cycle = param(params, "cycle")) query.cycle = require_cycle_id(json(*cycle), "cycle");
  if (auto budget = param(params, "time_budget")) query.time_budget = parse_seconds_text(*budget, "time_budget", kMaxTimeBudgetSeconds);
  if (auto limit = param(params, "limit")) query.limit = parse_count(*limit, "limit", 1, kMaxPrioritizeTests);
  if (auto shards = param(params, "shards")) query.shards = parse_count(*shards, "shards", 1, tcp::kMaxShards);
  if (auto format = param(params, "format")) {
    if (*format == "json") {
      query.format = PrioritizeResponseFormat::json;
    } else if (*format == "text") {
      query.format = PrioritizeResponseFormat::text;
    } else {
      reject("format must be json or text, got '" + *format + "'");
    }
  }
  return query;
}

std::optional<std::string> query_param(const httplib::Params& params, const char* key) { return param(params, key); }

std::size_t parse_count_param(const std::string& text, const char* field, std::size_t min, std::size_t max) {
  return parse_count(text, field, min, max);
}

std::size_t parse_evaluation_limit(const httplib::Params& params) {
  if (auto limit = param(params, "limit")) return parse_count(*limit, "limit", 1, kMaxEvaluationLimit);
  return kDefaultEvaluationLimit;
}

std::size_t parse_count_param(const httplib::Params& params, const char* key, std::size_t fallback, std::size_t min,
                              std::size_t max) {
  if (auto text = param(params, key)) return parse_count(*text, key, min, max);
  return fallback;
}

}  // namespace qprio::server
