#include "server/http/subset_request.h"

#include <array>

#include "core/tcp/subset.h"
#include "server/http/api_error.h"
#include "server/http/query_params.h"
#include "server/service/validation.h"

namespace qprio::server {

namespace {

static_assert(kMinConfidenceCycles == tcp::kMinConfidenceCycles);

enum Member { time_share, confidence, confidence_cycles, full_every, full, full_reason };
constexpr std::array<std::string_view, kSubsetMembers> kMembers = {"time_share", "confidence", "confidence_cycles",
                                                                   "full_every", "full",       "full_reason"};

std::string reason_rule() {
  return "full_reason must be 1 to " + std::to_string(kMaxFullReasonBytes) + " bytes of valid UTF-8";
}

// A member's value once read: the field set, or left empty with the refusal.
template <class T, class Read>
Refusal read_into(std::optional<T>& field, Read&& read) {
  T value{};
  Refusal refused = read(value);
  if (refused) return refused;
  field = std::move(value);
  return std::nullopt;
}

}  // namespace

std::size_t subset_member_index(std::string_view key) noexcept {
  for (std::size_t k = 0; k < kMembers.size(); ++k)
    if (kMembers[k] == key) return k;
  return kSubsetMembers;
}

Refusal read_subset_member(JsonReader& in, std::size_t member, ondemand::value& value, SubsetFields& fields) {
  const FieldName name(kMembers[member]);
  const bool absent = in.null(value);
  switch (member) {
    case time_share:
      fields.time_share.reset();
      if (absent) return std::nullopt;
      return read_into(fields.time_share, [&](double& v) { return read_share(in, value, name, 2, v); });
    case confidence:
      fields.confidence.reset();
      if (absent) return std::nullopt;
      return read_into(fields.confidence, [&](double& v) { return read_share(in, value, name, 2, v); });
    case confidence_cycles: {
      fields.confidence_cycles.reset();
      std::optional<std::uint64_t> cycles;
      if (absent) return std::nullopt;
      Refusal refused = read_into(cycles, [&](std::uint64_t& v) {
        return read_integer(in, value, name, 2, kMinConfidenceCycles, kMaxConfidenceCycles, v);
      });
      if (cycles) fields.confidence_cycles = static_cast<std::size_t>(*cycles);
      return refused;
    }
    case full_every:
      fields.full_every.reset();
      if (absent) return std::nullopt;
      return read_into(fields.full_every, [&](std::uint64_t& v) { return read_integer(in, value, name, 2, 0, kMaxFullEvery, v); });
    case full:
      fields.full = false;
      if (absent) return std::nullopt;
      return read_boolean(in, value, name, 2, true, fields.full);
    default:
      fields.full_reason.reset();
      if (absent) return std::nullopt;
      return read_into(fields.full_reason, [&](std::string& v) {
        return read_bounded_string(in, value, name, 2, kMaxFullReasonBytes, v);
      });
  }
}

void parse_subset_query(const httplib::Params& params, SubsetFields& fields) {
  if (auto text = query_param(params, "time_share")) fields.time_share = parse_share_text(*text, "time_share");
  if (auto text = query_param(params, "confidence")) fields.confidence = parse_share_text(*text, "confidence");
  if (auto text = query_param(params, "confidence_cycles")) {
    fields.confidence_cycles = static_cast<std::size_t>(
        parse_integer_text(*text, "confidence_cycles", kMinConfidenceCycles, kMaxConfidenceCycles));
  }
  if (auto text = query_param(params, "full_every")) fields.full_every = parse_integer_text(*text, "full_every", 0, kMaxFullEvery);
  if (auto text = query_param(params, "full")) {
    if (*text == "true" || *text == "1") {
      fields.full = true;
    } else if (*text == "false" || *text == "0") {
      fields.full = false;
    } else {
      throw bad_request("full must be true, false, 1 or 0, got '" + *text + "'");
    }
  }
  if (auto text = query_param(params, "full_reason")) {
    if (text->empty() || text->size() > kMaxFullReasonBytes || !valid_utf8(*text)) throw bad_request(reason_rule());
    fields.full_reason = std::move(*text);
  }
}

void check_single_subset(const std::optional<double>& time_budget, const SubsetFields& fields) {
  const char* first = time_budget ? "time_budget" : nullptr;
  const auto second = [&](const char* name) {
    throw bad_request(std::string(name) + " cannot be combined with " + first +
                      ": give at most one of time_budget, time_share, confidence");
  };
  if (fields.time_share) {
    if (first) second("time_share");
    first = "time_share";
  }
  if (fields.confidence && first) second("confidence");
}

}  // namespace qprio::server
