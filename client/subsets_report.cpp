#include "client/subsets_report.h"

#include <cstdio>
#include <stdexcept>

#include "client/subset_request.h"

namespace qprio::client {

namespace {

std::string percent(const nlohmann::json& value) {
  if (!value.is_number()) return "-";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3g%%", value.get<double>() * 100.0);
  return buffer;
}

std::string seconds(const nlohmann::json& value) {
  if (!value.is_number()) return "-";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.4g s", value.get<double>());
  return buffer;
}

const nlohmann::json& member(const nlohmann::json& row, const char* key) {
  static const nlohmann::json none;
  if (!row.is_object()) return none;
  const auto it = row.find(key);
  return it == row.end() ? none : *it;
}

std::string padded(std::string text, std::size_t width) {
  if (text.size() < width) text.append(width - text.size(), ' ');
  return text;
}

// One row: the first column, then the figures of a share.
std::string row_text(const std::string& first, const nlohmann::json& row) {
  std::string line = padded(first, 22) + padded(percent(member(row, "failing_cycles_caught")), 16) +
                     padded(percent(member(row, "failures_caught")), 17) +
                     padded(seconds(member(row, "median_first_failure_seconds")), 22) +
                     padded(percent(member(row, "time_saved")), 12) + seconds(member(row, "seconds_saved"));
  if (const nlohmann::json& reason = member(row, "reason"); reason.is_string()) {
    line += "  (";
    line += reason.get<std::string>();
    line += ')';
  }
  while (!line.empty() && line.back() == ' ') line.pop_back();
  return line + "\n";
}

}  // namespace

std::optional<std::vector<double>> parse_share_list(std::string_view text) {
  std::vector<double> shares;
  while (true) {
    const std::size_t comma = text.find(',');
    const auto share = parse_share(text.substr(0, comma), true);
    if (!share || shares.size() == kMaxSubsetShares) return std::nullopt;
    shares.push_back(*share);
    if (comma == std::string_view::npos) break;
    text.remove_prefix(comma + 1);
  }
  return shares;
}

std::string subsets_table(const nlohmann::json& report) {
  if (!report.is_object() || !member(report, "shares").is_array() || !member(report, "cycles").is_number_unsigned())
    throw std::invalid_argument("qprio server's subsets answer has no \"shares\" array and \"cycles\" count");
  const nlohmann::json& project = member(report, "project");
  std::string out("project ");
  out += project.is_string() ? project.get<std::string>() : std::string("?");
  out += ": ";
  out += std::to_string(member(report, "cycles").get<std::size_t>());
  out += " failing cycles";
  const nlohmann::json& asked = member(report, "requested_cycles");
  if (asked.is_number_unsigned()) {
    out += " (the last ";
    out += std::to_string(asked.get<std::size_t>());
    out += " asked for)";
  }
  out += '\n';
  out += padded("subset", 22) + padded("cycles caught", 16) + padded("failures caught", 17) +
         padded("median first failure", 22) + padded("time saved", 12) + "seconds saved\n";
  for (const nlohmann::json& row : member(report, "shares")) {
    std::string first("share ");
    first += percent(member(row, "share"));
    out += row_text(first, row);
  }
  if (const nlohmann::json& targets = member(report, "confidence"); targets.is_array())
    for (const nlohmann::json& row : targets) {
      std::string first("confidence ");
      first += percent(member(row, "confidence"));
      first += " -> ";
      first += percent(member(row, "share"));
      out += row_text(first, row);
    }
  return out;
}

}  // namespace qprio::client
