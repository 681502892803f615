// qprio's own CSV: cycle,test,verdict,duration[,feature...]. Verdicts are the words of
// tcp::parse_verdict; an empty feature cell means the test did not report that feature.
#include <array>

#include "core/replay/readers.h"

namespace qprio::replay::detail {

Dataset read_qprio_csv(text::LineCursor& lines, const Header& header) {
  constexpr std::array<std::string_view, 4> kLeading = {"cycle", "test", "verdict", "duration"};
  if (header.names.size() < kLeading.size())
    throw DatasetError(header.line, "bad header: the csv format starts with cycle,test,verdict,duration");
  for (std::size_t i = 0; i < kLeading.size(); ++i)
    if (header.names[i] != kLeading[i])
      throw DatasetError(header.line, "bad header: column " + std::to_string(i + 1) + " must be '" +
                                          std::string(kLeading[i]) + "', found " +
                                          text::quote_for_message(header.names[i]));

  CycleCollector cycles;
  const std::size_t rows = for_each_row(lines, header, ',', [&](const auto& f, std::size_t n) {
    const std::string_view cycle = key_field(f[0], "cycle", "cycle id", n);
    const std::string_view test = key_field(f[1], "test", "test name", n);
    const auto verdict = tcp::parse_verdict(text::trim(f[2]));
    if (!verdict)
      throw DatasetError(n, "column 'verdict': unknown verdict " + text::quote_for_message(f[2]) +
                                " (expected passed, failed, error or skipped)");
    const double duration = duration_field(f[3], "duration", n);

    tcp::TestResult& result = cycles.add(cycle, n);
    result.test = std::string(test);
    result.verdict = *verdict;
    result.duration = duration;
    for (std::size_t col = kLeading.size(); col < f.size(); ++col) {
      if (text::trim(f[col]).empty()) continue;
      result.features.emplace_back(header.names[col], number_field(f[col], header.names[col], n));
    }
  });
  return std::move(cycles).finish(Format::csv, rows);
}

}  // namespace qprio::replay::detail
