#include "server/http/subset_request.h"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>

#include "core/tcp/subset.h"
#include "server/http/api_error.h"
#include "server/http/json_input.h"
#include "server/service/validation.h"

namespace qprio::server {

namespace {

using nlohmann::json;

static_assert(kMinConfidenceCycles == tcp::kMinConfidenceCycles);

[[noreturn]] void reject(const std::string& message) { throw bad_request(message); }

std::string shown(const json& value) { return value.dump(-1, ' ', false, json::error_handler_t::replace); }

// The members in the order a body is checked (and the one their messages are given in).
constexpr std::array<std::string_view, 6> kMembers = {"time_share",  "confidence", "confidence_cycles",
                                                      "full_every", "full",       "full_reason"};

double require_share(const json& value, const std::string& field) {
  if (!value.is_number() || !std::isfinite(value.get<double>()) || value.get<double>() <= 0.0 ||
      value.get<double>() > 1.0) {
    reject(field + " must be a number in (0, 1], got " + shown(value));
  }
  return value.get<double>();
}

// An integer in min..max (2.0 counts as 2; 2.5, "2" and -1 are refused).
std::uint64_t require_integer(const json& value, const std::string& field, std::uint64_t min, std::uint64_t max) {
  const auto refuse = [&] {
    reject(field + " must be an integer in " + std::to_string(min) + ".." + std::to_string(max) + ", got " +
           shown(value));
  };
  std::uint64_t n = 0;
  if (value.is_number_unsigned()) {
    n = value.get<std::uint64_t>();
  } else if (value.is_number_float()) {
    const double d = value.get<double>();
    if (!std::isfinite(d) || d != std::floor(d) || d < 0 || d > static_cast<double>(max)) refuse();
    n = static_cast<std::uint64_t>(d);
  } else {
    refuse();
  }
  if (n < min || n > max) refuse();
  return n;
}

std::string require_reason(const json& value) {
  if (!value.is_string()) reject("full_reason must be a string");
  const auto& text = value.get_ref<const std::string&>();
  if (text.empty() || text.size() > kMaxFullReasonBytes || !valid_utf8(text)) {
    reject("full_reason must be 1 to " + std::to_string(kMaxFullReasonBytes) + " bytes of valid UTF-8");
  }
  return text;
}

std::optional<std::string> param(const httplib::Params& params, const char* key) {
  const auto range = params.equal_range(key);
  if (range.first == range.second) return std::nullopt;
  if (std::next(range.first) != range.second) reject(std::string(key) + " may be given only once");
  return range.first->second;
}

// A plain decimal number (from_chars: no blanks, no sign games) in (0, 1].
double share_text(const std::string& text, const std::string& field) {
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value, std::chars_format::general);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || !std::isfinite(value) || value <= 0.0 ||
      value > 1.0) {
    reject(field + " must be a number in (0, 1], got '" + text + "'");
  }
  return value;
}

std::uint64_t integer_text(const std::string& text, const std::string& field, std::uint64_t min, std::uint64_t max) {
  std::uint64_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || value < min || value > max) {
    reject(field + " must be an integer in " + std::to_string(min) + ".." + std::to_string(max) + ", got '" + text +
           "'");
  }
  return value;
}

}  // namespace

bool is_subset_member(std::string_view key) noexcept {
  for (const auto member : kMembers)
    if (member == key) return true;
  return false;
}

void parse_subset_member(std::string_view key, const json& value, SubsetFields& fields) {
  if (key == "time_share") {
    fields.time_share = require_share(value, "time_share");
  } else if (key == "confidence") {
    fields.confidence = require_share(value, "confidence");
  } else if (key == "confidence_cycles") {
    fields.confidence_cycles =
        static_cast<std::size_t>(require_integer(value, "confidence_cycles", kMinConfidenceCycles, kMaxConfidenceCycles));
  } else if (key == "full_every") {
    fields.full_every = require_integer(value, "full_every", 0, kMaxFullEvery);
  } else if (key == "full") {
    if (!value.is_boolean()) reject("full must be a boolean, got " + shown(value));
    fields.full = value.get<bool>();
  } else if (key == "full_reason") {
    fields.full_reason = require_reason(value);
  }
}

void parse_subset_members(const json& body, SubsetFields& fields) {
  for (const auto member : kMembers) {
    const auto it = body.find(member);
    if (it != body.end() && !it->is_null()) parse_subset_member(member, *it, fields);
  }
}

void parse_subset_query(const httplib::Params& params, SubsetFields& fields) {
  if (auto text = param(params, "time_share")) fields.time_share = share_text(*text, "time_share");
  if (auto text = param(params, "confidence")) fields.confidence = share_text(*text, "confidence");
  if (auto text = param(params, "confidence_cycles")) {
    fields.confidence_cycles =
        static_cast<std::size_t>(integer_text(*text, "confidence_cycles", kMinConfidenceCycles, kMaxConfidenceCycles));
  }
  if (auto text = param(params, "full_every")) fields.full_every = integer_text(*text, "full_every", 0, kMaxFullEvery);
  if (auto text = param(params, "full")) {
    if (*text == "true" || *text == "1") {
      fields.full = true;
    } else if (*text == "false" || *text == "0") {
      fields.full = false;
    } else {
      reject("full must be true, false, 1 or 0, got '" + *text + "'");
    }
  }
  if (auto text = param(params, "full_reason")) fields.full_reason = require_reason(json(*text));
}

void check_single_subset(const std::optional<double>& time_budget, const SubsetFields& fields) {
  const char* first = time_budget ? "time_budget" : nullptr;
  const auto second = [&](const char* name) {
    reject(std::string(name) + " cannot be combined with " + first +
           ": give at most one of time_budget, time_share, confidence");
  };
  if (fields.time_share) {
    if (first) second("time_share");
    first = "time_share";
  }
  if (fields.confidence && first) second("confidence");
}

SettingsRequest parse_settings_body(std::string_view body) {
  const json parsed = parse_json_body(body);
  if (!parsed.is_object()) reject("the request body must be a JSON object");
  std::string unknown;
  for (const auto& [key, value] : parsed.items()) {
    if (key == "full_every") continue;
    if (!unknown.empty()) unknown += ", ";
    unknown += key;
  }
  if (!unknown.empty()) reject("unknown settings: " + unknown + " (known: full_every)");
  const auto it = parsed.find("full_every");
  if (it == parsed.end()) reject("full_every is required");
  SettingsRequest request;
  request.full_every = require_integer(*it, "full_every", 0, kMaxFullEvery);
  return request;
}

SubsetsQuery parse_subsets_query(const httplib::Params& params) {
  SubsetsQuery query;
  if (auto text = param(params, "shares")) {
    query.shares.clear();
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = text->find(',', start);
      const std::string item = text->substr(start, comma == std::string::npos ? std::string::npos : comma - start);
      if (query.shares.size() == kMaxReportShares) {
        reject("shares may hold at most " + std::to_string(kMaxReportShares) + " values");
      }
      std::string field = "shares[";
      field.append(std::to_string(query.shares.size())).append("]");
      query.shares.push_back(share_text(item, field));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
  }
  if (auto text = param(params, "cycles")) {
    query.cycles = static_cast<std::size_t>(integer_text(*text, "cycles", 1, kMaxConfidenceCycles));
  }
  return query;
}

}  // namespace qprio::server
