// The members of request bodies as the API's rules read them, one reader per kind of field: each takes
// one JSON value from a JsonReader, consumes it and either stores what it read or answers the refusal
// that names the field ("results[3].duration must be finite and >= 0"). A refused value is still read
// through as JSON, so a syntax error anywhere in the body is the answer before any refusal. Strings come
// out of simdjson as well-formed UTF-8, so only their lengths are left to check.
// Pure functions over the reader; thread-safe for distinct readers.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "server/http/json_reader.h"

namespace qprio::server {

// Why a member was refused (its message, naming it); empty: accepted.
using Refusal = std::optional<std::string>;

// The name a refusal gives a field, built only when a message needs it (a 100,000-test body would
// otherwise build 300,000 of them): "cycle", "tests[7]", "results[3].duration".
class FieldName {
 public:
  FieldName(const char* name) noexcept : list_(name) {}  // a plain name converts
  FieldName(std::string_view name) noexcept : list_(name) {}
  FieldName(std::string_view list, std::size_t index, std::string_view member = {}) noexcept
      : list_(list), index_(index), member_(member) {}
  std::string str() const;
  // The name followed by `rest` (" must be a string").
  std::string operator+(std::string_view rest) const { return str().append(rest); }

 private:
  static constexpr std::size_t kNoIndex = static_cast<std::size_t>(-1);
  std::string_view list_;
  std::size_t index_ = kNoIndex;
  std::string_view member_;
};

// The refusals of one object's members, one slot per member: a repeated member's last value decides (as
// a JSON object holds it), and the first refusal is answered in the fixed order the slots are listed.
template <std::size_t N>
struct MemberRefusals {
  std::array<Refusal, N> slot;
  Refusal first() const {
    for (const auto& r : slot)
      if (r) return r;
    return std::nullopt;
  }
};

// `depth` below is the depth the value sits at (1 for the body itself, 2 for its members).

// A string; "NAME must be a string" otherwise.
Refusal read_string(JsonReader& in, ondemand::value& value, const FieldName& name, std::size_t depth,
                    std::string_view& out);
// A string of 1..max_bytes bytes; "NAME must be 1 to MAX bytes of valid UTF-8" otherwise. The view form
// points into the reader's body (valid while the reader is).
Refusal read_bounded_string(JsonReader& in, ondemand::value& value, const FieldName& name, std::size_t depth,
                            std::size_t max_bytes, std::string_view& out);
Refusal read_bounded_string(JsonReader& in, ondemand::value& value, const FieldName& name, std::size_t depth,
                            std::size_t max_bytes, std::string& out);
// A cycle id (valid_cycle_id).
Refusal read_cycle_id(JsonReader& in, ondemand::value& value, const FieldName& name, std::size_t depth,
                      std::string& out);
// A number of seconds in 0..max (-0 reads as 0).
Refusal read_seconds(JsonReader& in, ondemand::value& value, const FieldName& name, std::size_t depth, double max,
                     double& out);
// A number in (0, 1].
Refusal read_share(JsonReader& in, ondemand::value& value, const FieldName& name, std::size_t depth, double& out);
// An integer in min..max: 2.0 counts as 2; 2.5, "2" and -1 are refused, quoting the value.
Refusal read_integer(JsonReader& in, ondemand::value& value, const FieldName& name, std::size_t depth,
                     std::uint64_t min, std::uint64_t max, std::uint64_t& out);
// true or false; the refusal quotes the value when `quoted`.
Refusal read_boolean(JsonReader& in, ondemand::value& value, const FieldName& name, std::size_t depth, bool quoted,
                     bool& out);
// changed_files (a member of the body): an array of at most kMaxChangedFiles repository-relative paths,
// each refusal naming its index ("changed_files[3]"). Read as given (order and repeats are kept).
Refusal read_changed_files(JsonReader& in, ondemand::value& value, std::vector<std::string>& out);

}  // namespace qprio::server
