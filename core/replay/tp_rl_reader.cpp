// The enriched Apache Commons files of moji1/tp_rl. The verdict is `current_failures` > 0 and the
// duration `time`; both are this cycle's labels and never become features. The history columns are
// left out too (qprio keeps its own history), so the features are the static code metrics only.
#include <array>
#include <cctype>

#include "core/replay/readers.h"

namespace qprio::replay::detail {

namespace {

constexpr std::array<std::string_view, 4> kIdentity = {"test_class_name", "cycle_id", "tests", "time_since"};
constexpr std::array<std::string_view, 3> kLabels = {"current_failures", "failures_%", "time"};

bool all_digits(std::string_view s) {
  if (s.empty()) return false;
  for (char c : s)
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  return true;
}

// failures_0..failures_3 and time_0 (and any longer window) are earlier cycles' labels.
bool is_history_column(std::string_view name) {
  for (std::string_view prefix : {std::string_view("failures_"), std::string_view("time_")})
    if (name.substr(0, prefix.size()) == prefix && all_digits(name.substr(prefix.size()))) return true;
  return false;
}

bool is_feature_column(std::string_view name) {
  for (std::string_view n : kIdentity)
    if (n == name) return false;
  for (std::string_view n : kLabels)
    if (n == name) return false;
  return !is_history_column(name);
}

}  // namespace

Dataset read_tp_rl(text::LineCursor& lines, const Header& header) {
  const std::size_t name_col = header.require("test_class_name", Format::tp_rl);
  const std::size_t cycle_col = header.require("cycle_id", Format::tp_rl);
  const std::size_t failures_col = header.require("current_failures", Format::tp_rl);
  const std::size_t time_col = header.require("time", Format::tp_rl);
  std::vector<std::size_t> feature_cols;
  for (std::size_t i = 0; i < header.names.size(); ++i)
    if (is_feature_column(header.names[i])) feature_cols.push_back(i);

  CycleCollector cycles;
  const std::size_t rows = for_each_row(lines, header, ',', [&](const auto& f, std::size_t n) {
    const std::string_view test = key_field(f[name_col], "test_class_name", "test name", n);
    const std::string_view cycle = key_field(f[cycle_col], "cycle_id", "cycle id", n);
    const double failures = number_field(f[failures_col], "current_failures", n);
    if (failures < 0.0)
      throw DatasetError(n, "column 'current_failures': " + text::quote_for_message(f[failures_col]) +
                                " is negative (it counts failing test methods)");
    const double duration = duration_field(f[time_col], "time", n);

    tcp::TestResult& result = cycles.add(cycle, n);
    result.test = std::string(test);
    result.verdict = failures > 0.0 ? tcp::Verdict::failed : tcp::Verdict::passed;
    result.duration = duration;
    result.features.reserve(feature_cols.size());
    for (std::size_t col : feature_cols)
      result.features.emplace_back(header.names[col], number_field(f[col], header.names[col], n));
  });
  return std::move(cycles).finish(Format::tp_rl, rows);
}

}  // namespace qprio::replay::detail
