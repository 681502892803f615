#include "server/http/api_requests.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <unordered_set>
#include <utility>

#include "core/tcp/shards.h"
#include "core/util/fnv1a.h"
#include "core/util/name_index.h"
#include "server/http/api_error.h"
#include "server/http/json_input.h"
#include "server/service/validation.h"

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

// ---- changed files and a result's file ----

std::string changed_file_field(std::size_t index) {
  return std::string("changed_files[").append(std::to_string(index)).append("]");
}

[[noreturn]] void reject_file_path(const std::string& field) {
  reject(field + " must be 1 to " + std::to_string(kMaxFilePathBytes) + " bytes of valid UTF-8");
}

// changed_files, a non-null value: an array of at most kMaxChangedFiles paths.
std::vector<std::string> parse_changed_files(const json& value) {
  if (!value.is_array()) reject("changed_files must be an array of repository-relative paths");
  if (value.size() > kMaxChangedFiles) {
    reject(changed_file_field(kMaxChangedFiles) + " is one too many: changed_files may hold at most " +
           std::to_string(kMaxChangedFiles) + " paths, got " + std::to_string(value.size()));
  }
  std::vector<std::string> files;
  files.reserve(value.size());
  std::size_t index = 0;
  for (const auto& item : value) {
    if (!item.is_string()) reject(changed_file_field(index) + " must be a string");
    const auto& path = item.get_ref<const std::string&>();
    if (!valid_file_path(path)) reject_file_path(changed_file_field(index));
    files.push_back(path);
    ++index;
  }
  canonical_changed_files(files);
  return files;
}

// The message name of results[index] (or of one of its members): built only for a message, since a
// 100,000-test body would otherwise build 300,000 of them.
std::string result_field(std::size_t index, std::string_view member = {}) {
  return std::string("results[").append(std::to_string(index)).append("]").append(member);
}

// results[index].features, a non-null value.
void parse_features(const json& features, std::size_t index, tcp::TestResult& result) {
  const auto at = [index](std::string_view member) { return result_field(index, member); };
  if (!features.is_object()) reject(at(".features") + " must be an object of numbers");
  if (features.size() > kMaxFeaturesPerResult) {
    reject(at(".features") + " may hold at most " + std::to_string(kMaxFeaturesPerResult) + " entries");
  }
  result.features.reserve(features.size());
  for (const auto& [name, value] : features.items()) {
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

tcp::TestResult parse_result(const json& item, std::size_t index) {
  auto at = [index](std::string_view member = {}) { return result_field(index, member); };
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
    parse_features(*features, index, result);
  }

  if (const auto file = item.find("file"); file != item.end() && !file->is_null()) {
    if (!file->is_string()) reject(at(".file") + " must be a string");
    const auto& path = file->get_ref<const std::string&>();
    if (!valid_file_path(path)) reject_file_path(at(".file"));
    result.file = path;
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

// Two FNV-1a streams of 64 bits (different bases) over a length-prefixed canonical encoding, fed in one
// loop: the same values as two Fnv1a64 fed one after the other, with the two multiply chains overlapping.
struct Fnv {
  std::uint64_t a, b;
  void bytes(const void* data, std::size_t n) {
    const auto* p = static_cast<const std::uint8_t*>(data);
    std::uint64_t x = a, y = b;
    for (std::size_t k = 0; k < n; ++k) {
      x = (x ^ p[k]) * util::Fnv1a64::kPrime;
      y = (y ^ p[k]) * util::Fnv1a64::kPrime;
    }
    a = x;
    b = y;
  }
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

// ---- a cycle's executed order ----

std::string executed_field(std::size_t index) {
  return std::string("executed_order[").append(std::to_string(index)).append("]");
}

// The refusal of the first entry of `order` that is not the id of one of `results` or repeats an earlier
// entry; empty when every entry is sound. Each name is looked up in sets of views: no copies.
std::optional<std::string> executed_order_error(std::span<const std::string> order,
                                                const std::vector<tcp::TestResult>& results) {
  // An order longer than the results' distinct tests has an unknown or repeated entry: the loop names it.
  std::unordered_set<std::string_view> tests, seen;
  tests.reserve(results.size());
  seen.reserve(order.size());
  for (const auto& r : results) tests.insert(r.test);
  for (std::size_t k = 0; k < order.size(); ++k) {
    if (!tests.contains(order[k])) return executed_field(k) + " is not the test of any of the results";
    if (!seen.insert(order[k]).second) return executed_field(k) + " repeats a test listed earlier";
  }
  return std::nullopt;
}

// executed_order, a non-null value of the tree path, checked against the parsed results.
std::vector<std::string> parse_executed_order(const json& value, const std::vector<tcp::TestResult>& results) {
  if (!value.is_array()) reject("executed_order must be an array of test ids, in the order the tests ran");
  std::vector<std::string> order;
  order.reserve(std::min<std::size_t>(value.size(), results.size() + 1));
  std::size_t index = 0;
  for (const auto& item : value) {
    if (!item.is_string()) reject(executed_field(index) + " must be a string");
    order.push_back(item.get<std::string>());
    if (order.size() > results.size()) break;  // holds an unknown or repeated entry: named below
    ++index;
  }
  if (const auto error = executed_order_error(order, results)) reject(*error);
  return order;
}

bool scan_executed_order(JsonScanner& in, std::vector<std::string>& order) {
  if (!in.consume('[')) return false;
  if (in.consume(']')) return true;
  do {
    if (order.size() == kMaxResultsPerCycle) return false;
    if (!in.string(order.emplace_back())) return false;
  } while (in.consume(','));
  return in.consume(']');
}

// ---- the fast path of the two large bodies ----
// A POST of a 100,000-test cycle is 8 MB of JSON; its json tree (a std::map per result) cost more than
// everything else but the store. The bodies are read straight into the typed request by JsonScanner
// instead. The fast path only ever answers for a body the tree path accepts, with the same request: on
// anything unusual (a syntax error, a duplicate member, a \u escape, a signed number, a value that fails
// validation) it answers nothing and the body goes through parse_json_body and the parse_*_request below,
// the one home of every error message. Small members (cycle, time_budget, shards, features) are parsed
// from their own text by nlohmann and checked by the same functions the tree path uses.

// The member's value as nlohmann parses it (its text was checked by the scanner).
std::optional<json> small_value(JsonScanner& in) {
  const auto text = in.value(1);
  if (!text) return std::nullopt;
  return json::parse(*text);
}

// A scanned string is well-formed UTF-8 already (JsonScanner::string), so of valid_test_name only the
// length bounds are left to check.
bool valid_scanned_test_name(std::string_view name) noexcept { return !name.empty() && name.size() <= kMaxTestNameBytes; }

// A scanned path is well-formed UTF-8 already: only the length bounds are left to check.
bool valid_scanned_path(std::string_view path) noexcept { return !path.empty() && path.size() <= kMaxFilePathBytes; }

bool scan_changed_files(JsonScanner& in, std::vector<std::string>& files) {
  if (!in.consume('[')) return false;
  if (in.consume(']')) return true;
  do {
    if (files.size() == kMaxChangedFiles) return false;
    if (!in.string(files.emplace_back()) || !valid_scanned_path(files.back())) return false;
  } while (in.consume(','));
  if (!in.consume(']')) return false;
  canonical_changed_files(files);
  return true;
}

bool scan_tests(JsonScanner& in, std::string_view rest, util::NameList& tests) {
  if (!in.consume('[')) return false;
  if (in.consume(']')) return true;
  // Room for every name in the index at once: each name takes two of the quotes left in the body (the few
  // other strings only make the bound loose), so it never rehashes 100,000 names. The list itself grows
  // by doubling: one exact 3 MB block per request, on a new worker thread each time, stayed resident in
  // the threads' malloc arenas (steady RSS 66 -> 180 MiB after 20 such requests, scale_bench). The names
  // are copied from the body into the list's one buffer: no allocation per name.
  const std::size_t bound = std::min<std::size_t>(static_cast<std::size_t>(std::count(rest.begin(), rest.end(), '"')) / 2,
                                                  kMaxPrioritizeTests);
  // Distinct names in first-seen order; the index holds positions in `tests`, no copies of names.
  util::NameIndex distinct(bound, [&](std::uint32_t k) -> std::string_view { return tests[k]; });
  std::size_t count = 0;
  std::string_view name;
  std::string escaped;
  do {
    if (!in.string(name, escaped) || !valid_scanned_test_name(name) || ++count > kMaxPrioritizeTests) return false;
    if (distinct.find_or_add(name, static_cast<std::uint32_t>(tests.size())) == tests.size()) tests.push_back(name);
  } while (in.consume(','));
  return in.consume(']');
}

std::optional<PrioritizeRequest> scan_prioritize_request(std::string_view body) {
  JsonScanner in(body);
  PrioritizeRequest request;
  bool tests = false, cycle = false, budget = false, shards = false, changes = false;
  std::vector<std::string> subset_seen;
  if (!in.consume('{')) return std::nullopt;
  if (!in.consume('}')) {
    std::string key;
    do {
      if (!in.string(key) || !in.consume(':')) return std::nullopt;
      const auto once = [](bool& seen) { return !std::exchange(seen, true); };
      if (key == "tests") {
        if (!once(tests) || !scan_tests(in, in.rest(), request.tests)) return std::nullopt;
      } else if (key == "changed_files") {
        if (!once(changes) || !scan_changed_files(in, request.changed_files)) return std::nullopt;
      } else if (key == "cycle" || key == "time_budget" || key == "shards") {
        if (!once(key == "cycle" ? cycle : key == "shards" ? shards : budget)) return std::nullopt;
        const auto value = small_value(in);
        if (!value) return std::nullopt;
        if (value->is_null()) continue;
        if (key == "cycle") request.cycle = require_cycle_id(*value, "cycle");
        if (key == "time_budget") request.time_budget = require_seconds(*value, "time_budget", kMaxTimeBudgetSeconds);
        if (key == "shards") request.shards = require_shards(*value);
      } else if (is_subset_member(key)) {
        // A repeated member is the tree path's refusal to name.
        if (std::find(subset_seen.begin(), subset_seen.end(), key) != subset_seen.end()) return std::nullopt;
        subset_seen.push_back(key);
        const auto value = small_value(in);
        if (!value) return std::nullopt;
        if (!value->is_null()) parse_subset_member(key, *value, request.subset);
      } else if (!in.value(1)) {
        return std::nullopt;
      }
    } while (in.consume(','));
    if (!in.consume('}')) return std::nullopt;
  }
  if (!in.at_end() || !tests) return std::nullopt;
  check_single_subset(request.time_budget, request.subset);
  return request;
}

bool scan_result(JsonScanner& in, std::size_t index, std::string& key, tcp::TestResult& result) {
  if (!in.consume('{')) return false;
  bool test = false, verdict = false, duration = false, flaky = false, features = false, file = false;
  if (!in.consume('}')) {
    do {
      if (!in.string(key) || !in.consume(':')) return false;
      const auto once = [](bool& seen) { return !std::exchange(seen, true); };
      if (key == "test") {
        if (!once(test) || !in.string(result.test) || !valid_scanned_test_name(result.test)) return false;
      } else if (key == "verdict") {
        if (!once(verdict) || !in.string(key)) return false;
        const auto parsed = tcp::parse_verdict(key);
        if (!parsed) return false;
        result.verdict = *parsed;
      } else if (key == "duration") {
        const auto seconds = once(duration) ? in.unsigned_number() : std::nullopt;
        if (!seconds || !is_valid_seconds(json(*seconds), kMaxDurationSeconds)) return false;
        result.duration = *seconds;
      } else if (key == "flaky") {
        const auto value = once(flaky) ? in.literal() : std::nullopt;
        if (!value) return false;
        result.flaky = value->is_boolean() && value->get<bool>();
      } else if (key == "features") {
        const auto value = once(features) ? small_value(in) : std::nullopt;
        if (!value) return false;
        if (!value->is_null()) parse_features(*value, index, result);
      } else if (key == "file") {
        if (!once(file) || !in.string(result.file) || !valid_scanned_path(result.file)) return false;
      } else if (!in.value(3)) {
        return false;
      }
    } while (in.consume(','));
    if (!in.consume('}')) return false;
  }
  return test && verdict && duration;
}

bool scan_results(JsonScanner& in, std::vector<tcp::TestResult>& results) {
  if (!in.consume('[')) return false;
  if (in.consume(']')) return true;
  // Every result is an object, so the braces left bound their count: one allocation for the list.
  const std::string_view rest = in.rest();
  results.reserve(std::min<std::size_t>(static_cast<std::size_t>(std::count(rest.begin(), rest.end(), '{')),
                                        kMaxResultsPerCycle));
  std::string key;
  do {
    if (results.size() == kMaxResultsPerCycle) return false;
    const std::size_t index = results.size();
    if (!scan_result(in, index, key, results.emplace_back())) return false;
  } while (in.consume(','));
  return in.consume(']');
}

std::optional<CycleRequest> scan_cycle_request(std::string_view body) {
  JsonScanner in(body);
  CycleRequest request;
  bool cycle = false, results = false, revision = false, changes = false, executed = false;
  if (!in.consume('{')) return std::nullopt;
  if (!in.consume('}')) {
    std::string key;
    do {
      if (!in.string(key) || !in.consume(':')) return std::nullopt;
      const auto once = [](bool& seen) { return !std::exchange(seen, true); };
      if (key == "results") {
        if (!once(results) || !scan_results(in, request.results)) return std::nullopt;
      } else if (key == "changed_files") {
        if (!once(changes) || !scan_changed_files(in, request.changed_files)) return std::nullopt;
      } else if (key == "executed_order") {
        if (!once(executed) || !scan_executed_order(in, request.executed_order)) return std::nullopt;
      } else if (key == "cycle") {
        const auto value = once(cycle) ? small_value(in) : std::nullopt;
        if (!value) return std::nullopt;
        request.cycle = require_cycle_id(*value, "cycle");
      } else if (key == "revision") {
        const auto value = once(revision) ? small_value(in) : std::nullopt;
        if (!value || !(value->is_null() || value->is_string())) return std::nullopt;
        if (value->is_null()) continue;
        const auto& text = value->get_ref<const std::string&>();
        if (text.empty() || text.size() > kMaxRevisionBytes || !valid_utf8(text)) return std::nullopt;
        request.revision = text;
      } else if (!in.value(1)) {
        return std::nullopt;
      }
    } while (in.consume(','));
    if (!in.consume('}')) return std::nullopt;
  }
  if (!in.at_end() || !cycle || !results) return std::nullopt;
  // Checked once the results are known (the member may come first); a refusal goes to the tree path.
  if (executed_order_error(request.executed_order, request.results)) return std::nullopt;
  return request;
}

// The fast path's answer, or nothing when the body is left to the tree path (a refusal it met included).
template <class Scan>
auto scanned(Scan&& scan, std::string_view body) -> decltype(scan(body)) {
  try {
    return scan(body);
  } catch (const ApiError&) {
    return std::nullopt;
  } catch (const json::exception&) {
    return std::nullopt;
  }
}

}  // namespace

void canonical_changed_files(std::vector<std::string>& files) {
  std::sort(files.begin(), files.end());
  files.erase(std::unique(files.begin(), files.end()), files.end());
}

std::string content_hash(const std::string& cycle, const std::vector<tcp::TestResult>& results,
                         const std::optional<std::string>& revision, std::span<const std::string> changed_files,
                         std::span<const std::string> executed_order) {
  // Two independent FNV streams give 128 bits: collisions between honest retries are out of reach.
  Fnv f{util::Fnv1a64::kOffsetBasis, 0x84222325cbf29ce4ULL};
  f.str(cycle);
  f.u64(results.size());
  for (const auto& r : results) {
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
    if (!r.file.empty()) {
      f.u64(kFlakyMark - 2);
      f.str(r.file);
    }
  }
  // After the counted results nothing else is fed, so the mark cannot be read as part of one.
  if (revision) {
    f.u64(kFlakyMark - 1);
    f.str(*revision);
  }
  // Counted, after the revision's mark (if any), behind a mark of its own.
  if (!changed_files.empty()) {
    f.u64(kFlakyMark - 3);
    f.u64(changed_files.size());
    for (const auto& file : changed_files) f.str(file);
  }
  // The same for the executed order (its order matters: it is the order the tests ran).
  if (!executed_order.empty()) {
    f.u64(kFlakyMark - 4);
    f.u64(executed_order.size());
    for (const auto& test : executed_order) f.str(test);
  }
  char out[33];
  std::snprintf(out, sizeof out, "%016llx%016llx", static_cast<unsigned long long>(f.a),
                static_cast<unsigned long long>(f.b));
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
  if (const auto changes = body.find("changed_files"); changes != body.end() && !changes->is_null()) {
    request.changed_files = parse_changed_files(*changes);
  }
  if (const auto executed = body.find("executed_order"); executed != body.end() && !executed->is_null()) {
    request.executed_order = parse_executed_order(*executed, request.results);
  }
  request.content_hash =
      content_hash(request.cycle, request.results, request.revision, request.changed_files, request.executed_order);
  return request;
}

std::optional<CycleRequest> scan_cycle_body(std::string_view body) {
  auto request = scanned(scan_cycle_request, body);
  if (request) {
    request->content_hash =
        content_hash(request->cycle, request->results, request->revision, request->changed_files, request->executed_order);
  }
  return request;
}

std::optional<PrioritizeRequest> scan_prioritize_body(std::string_view body) {
  return scanned(scan_prioritize_request, body);
}

CycleRequest parse_cycle_body(std::string_view body) {
  if (auto request = scan_cycle_body(body)) return std::move(*request);
  return parse_cycle_request(parse_json_body(body));
}

PrioritizeRequest parse_prioritize_body(std::string_view body) {
  if (auto request = scan_prioritize_body(body)) return std::move(*request);
  return parse_prioritize_request(parse_json_body(body));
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
  request.tests.reserve(tests->size(), 0);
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
  if (const auto changes = body.find("changed_files"); changes != body.end() && !changes->is_null()) {
    request.changed_files = parse_changed_files(*changes);
  }
  parse_subset_members(body, request.subset);
  check_single_subset(request.time_budget, request.subset);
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
  parse_subset_query(params, query.subset);
  check_single_subset(query.time_budget, query.subset);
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
