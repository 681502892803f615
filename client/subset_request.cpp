#include "client/subset_request.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "client/duration_text.h"

namespace qprio::client {

namespace {

std::optional<double> parse_number(std::string_view text) noexcept {
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value, std::chars_format::fixed);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || !std::isfinite(value))
    return std::nullopt;
  return value;
}

// "90%", "23.5%", "0.5%": three significant digits, the same in the plugins.
std::string percent_text(double share) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g%%", share * 100.0);
  return buffer;
}

std::string seconds_text(double seconds) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g s", seconds);
  return buffer;
}

const nlohmann::json* field(const nlohmann::json& object, const char* key) {
  if (!object.is_object()) return nullptr;
  const auto it = object.find(key);
  return it == object.end() ? nullptr : &*it;
}

// What was asked, as the answer's "subset" names it (or the request, from an older qpriod).
std::string asked_text(const SubsetRequest& request, const nlohmann::json* subset) {
  const auto number = [&](const char* key, std::optional<double> asked) -> std::optional<double> {
    if (const nlohmann::json* v = subset ? field(*subset, key) : nullptr; v && v->is_number()) return v->get<double>();
    return asked;
  };
  if (const auto c = number("confidence", request.confidence)) {
    std::string text = "confidence " + percent_text(*c);
    if (const nlohmann::json* cycles = subset ? field(*subset, "cycles") : nullptr; cycles && cycles->is_number_unsigned())
      text += " over " + std::to_string(cycles->get<std::size_t>()) + " failing cycles";
    return text;
  }
  if (const auto s = number("time_share", request.time_share)) return "time share " + percent_text(*s);
  if (const auto b = number("time_budget", request.time_budget)) return "time budget " + seconds_text(*b);
  return "subset";
}

}  // namespace

std::optional<double> parse_share(std::string_view text, bool allow_fraction) noexcept {
  if (!text.empty() && text.back() == '%') {
    const auto percent = parse_number(text.substr(0, text.size() - 1));
    if (!percent || !(*percent > 0.0) || *percent > 100.0) return std::nullopt;
    return *percent / 100.0;
  }
  if (!allow_fraction) return std::nullopt;
  const auto fraction = parse_number(text);
  if (!fraction || !(*fraction > 0.0) || *fraction > 1.0) return std::nullopt;
  return fraction;
}

std::optional<TimeBudgetText> parse_time_budget(std::string_view text) noexcept {
  TimeBudgetText budget;
  if (!text.empty() && text.back() == '%') {
    budget.share = parse_share(text, false);
    if (!budget.share) return std::nullopt;
    return budget;
  }
  budget.seconds = parse_duration_seconds(text);
  if (!budget.seconds) return std::nullopt;
  return budget;
}

std::optional<long long> parse_full_every(std::string_view text) noexcept {
  long long value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || value < 0 || value > kMaxFullEvery)
    return std::nullopt;
  return value;
}

std::optional<std::string> full_run_reason(const char* qprio_full, const std::optional<std::string>& commit_message) {
  if (qprio_full != nullptr) {
    const std::string value(qprio_full);
    if (value == "1" || value == "true" || value == "yes") return "QPRIO_FULL=" + value;
  }
  if (commit_message && commit_message->find("[qprio full]") != std::string::npos)
    return std::string("the commit message says [qprio full]");
  return std::nullopt;
}

nlohmann::json subset_fields(const SubsetRequest& request, std::size_t budget_scale) {
  nlohmann::json fields = nlohmann::json::object();
  if (request.time_budget) fields["time_budget"] = *request.time_budget * static_cast<double>(budget_scale);
  if (request.time_share) fields["time_share"] = *request.time_share;
  if (request.confidence) fields["confidence"] = *request.confidence;
  if (request.full_every) fields["full_every"] = *request.full_every;
  if (request.full_reason) {
    fields["full"] = true;
    fields["full_reason"] = *request.full_reason;
  }
  return fields;
}

std::optional<std::size_t> answered_selection(const nlohmann::json& answer, std::size_t order_size) noexcept {
  const nlohmann::json* selected = field(answer, "selected");
  if (selected == nullptr || !selected->is_number_unsigned()) return std::nullopt;
  std::size_t n = std::min(selected->get<std::size_t>(), order_size);
  if (n == 0 && order_size > 0) n = 1;  // never empty, whatever an answer says
  return n;
}

std::string describe_selection(const SubsetRequest& request, const nlohmann::json& answer, std::size_t selected,
                               std::size_t total, std::string_view unit) {
  const std::string count = std::to_string(selected) + " of " + std::to_string(total) + " " + std::string(unit);
  if (const nlohmann::json* full = field(answer, "full_run"); full && full->is_boolean() && full->get<bool>()) {
    const nlohmann::json* why = field(answer, "full_run_reason");
    return "full run: " + (why && why->is_string() ? why->get<std::string>() : std::string("everything selected")) +
           " (" + std::to_string(total) + " " + std::string(unit) + ")";
  }
  if (!request.any_subset()) return {};
  const nlohmann::json* subset = field(answer, "subset");
  std::string line = asked_text(request, subset);
  if (const nlohmann::json* reason = subset ? field(*subset, "reason") : nullptr; reason && reason->is_string())
    return line + ": everything selected: " + reason->get<std::string>() + " (" + count + ")";
  if (const nlohmann::json* share = subset ? field(*subset, "share") : nullptr; share && share->is_number())
    line += " -> " + percent_text(share->get<double>()) + " of the expected time,";
  else
    line += " ->";
  line += " " + count;
  if (const nlohmann::json* forced = subset ? field(*subset, "forced_first") : nullptr;
      forced && forced->is_boolean() && forced->get<bool>())
    line += " (nothing fitted: the first one is taken so the run is not empty)";
  return line;
}

}  // namespace qprio::client
