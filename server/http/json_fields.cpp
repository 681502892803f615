#include "server/http/json_fields.h"

#include <charconv>
#include <cmath>
#include <cstdio>

#include "server/service/validation.h"

namespace qprio::server {

namespace {

std::string bound_text(double max) {
  char bound[32];
  std::snprintf(bound, sizeof bound, "%g", max);
  return bound;
}

std::string bytes_rule(std::size_t max_bytes) {
  return " must be 1 to " + std::to_string(max_bytes) + " bytes of valid UTF-8";
}

}  // namespace

std::string FieldName::str() const {
  std::string name(list_);
  if (index_ != kNoIndex) name.append("[").append(std::to_string(index_)).append("]");
  return name.append(member_);
}

Refusal read_string(JsonReader& in, ondemand::value& value, const FieldName& name, std::size_t depth,
                    std::string_view& out) {
  if (in.kind(value) != ondemand::json_type::string) {
    in.skip(value, depth);
    return name + " must be a string";
  }
  out = in.string(value);
  return std::nullopt;
}

Refusal read_bounded_string(JsonReader& in, ondemand::value& value, const FieldName& name, std::size_t depth,
                            std::size_t max_bytes, std::string_view& out) {
  if (Refusal refused = read_string(in, value, name, depth, out)) return refused;
  if (out.empty() || out.size() > max_bytes) return name + bytes_rule(max_bytes);
  return std::nullopt;
}

Refusal read_bounded_string(JsonReader& in, ondemand::value& value, const FieldName& name, std::size_t depth,
                            std::size_t max_bytes, std::string& out) {
  std::string_view text;
  if (Refusal refused = read_bounded_string(in, value, name, depth, max_bytes, text)) return refused;
  out.assign(text);
  return std::nullopt;
}

Refusal read_cycle_id(JsonReader& in, ondemand::value& value, const FieldName& name, std::size_t depth,
                      std::string& out) {
  std::string_view id;
  if (Refusal refused = read_string(in, value, name, depth, id)) return refused;
  if (!valid_cycle_id(id)) {
    return name + (" must be 1 to " + std::to_string(kMaxCycleIdBytes) +
                   " bytes of valid UTF-8 without control characters");
  }
  out.assign(id);
  return std::nullopt;
}

Refusal read_seconds(JsonReader& in, ondemand::value& value, const FieldName& name, std::size_t depth, double max,
                     double& out) {
  if (in.kind(value) != ondemand::json_type::number) {
    in.skip(value, depth);
    return name + " must be a number of seconds";
  }
  const double seconds = in.number(value);  // finite: a number beyond a double is malformed JSON
  if (!(seconds >= 0)) return name + " must be finite and >= 0";
  if (seconds > max) return name + (" must be at most " + bound_text(max) + " seconds");
  out = seconds == 0.0 ? 0.0 : seconds;  // -0 is 0 seconds
  return std::nullopt;
}

Refusal read_share(JsonReader& in, ondemand::value& value, const FieldName& name, std::size_t depth, double& out) {
  if (in.kind(value) == ondemand::json_type::number) {
    const std::string shown = std::string(value.raw_json_token());
    const double share = in.number(value);
    if (share > 0.0 && share <= 1.0) {
      out = share;
      return std::nullopt;
    }
    return name + (" must be a number in (0, 1], got " + shown.substr(0, shown.find_last_not_of(" \t\r\n") + 1));
  }
  return name + (" must be a number in (0, 1], got " + in.skip_shown(value, depth));
}

Refusal read_integer(JsonReader& in, ondemand::value& value, const FieldName& name, std::size_t depth,
                     std::uint64_t min, std::uint64_t max, std::uint64_t& out) {
  const auto refuse = [&](const std::string& shown) {
    return name + (" must be an integer in " + std::to_string(min) + ".." + std::to_string(max) + ", got " + shown);
  };
  if (in.kind(value) != ondemand::json_type::number) return refuse(in.skip_shown(value, depth));
  std::string_view token = value.raw_json_token();
  token = token.substr(0, token.find_last_not_of(" \t\r\n") + 1);
  const std::string shown(token);
  const double number = in.number(value);  // checks the token as JSON
  std::uint64_t n = 0;
  if (token.find_first_of(".eE") == std::string_view::npos) {
    // An integer as written: a sign makes it negative (-0 included), too many digits makes it too large.
    const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), n);
    if (token.front() == '-' || ec != std::errc() || end != token.data() + token.size()) return refuse(shown);
  } else {
    if (number != std::floor(number) || number < 0 || number > static_cast<double>(max)) return refuse(shown);
    n = static_cast<std::uint64_t>(number);
  }
  if (n < min || n > max) return refuse(shown);
  out = n;
  return std::nullopt;
}

Refusal read_boolean(JsonReader& in, ondemand::value& value, const FieldName& name, std::size_t depth, bool quoted,
                     bool& out) {
  if (in.kind(value) == ondemand::json_type::boolean) {
    out = in.boolean(value);
    return std::nullopt;
  }
  if (!quoted) {
    in.skip(value, depth);
    return name + " must be a boolean";
  }
  return name + (" must be a boolean, got " + in.skip_shown(value, depth));
}

Refusal read_changed_files(JsonReader& in, ondemand::value& value, std::vector<std::string>& out) {
  out.clear();
  if (in.kind(value) != ondemand::json_type::array) {
    in.skip(value, 2);
    return "changed_files must be an array of repository-relative paths";
  }
  ondemand::array paths = in.array(value, 2);
  std::size_t count = 0;
  Refusal first;
  in.elements(paths, [&](ondemand::value& path) {
    const FieldName name("changed_files", count++);
    std::string_view text;
    Refusal refused = read_bounded_string(in, path, name, 3, kMaxFilePathBytes, text);
    if (refused) {
      if (!first) first = std::move(refused);
    } else if (out.size() < kMaxChangedFiles) {
      out.emplace_back(text);
    }
  });
  if (count > kMaxChangedFiles) {
    return FieldName("changed_files", kMaxChangedFiles) +
           (" is one too many: changed_files may hold at most " + std::to_string(kMaxChangedFiles) + " paths, got " +
            std::to_string(count));
  }
  return first;
}

}  // namespace qprio::server
