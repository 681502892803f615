// RETECS / IOFROL histories: Name is the test, Verdict 1 = failed and 0 = passed, Duration as given.
// LastResults and every other column are ignored: qprio computes its own history from earlier cycles.
#include "core/replay/readers.h"

namespace qprio::replay::detail {

Dataset read_retecs(text::LineCursor& lines, const Header& header, char delimiter) {
  const std::size_t name_col = header.require("Name", Format::retecs);
  const std::size_t duration_col = header.require("Duration", Format::retecs);
  const std::size_t verdict_col = header.require("Verdict", Format::retecs);
  const std::size_t cycle_col = header.require("Cycle", Format::retecs);

  CycleCollector cycles;
  const std::size_t rows = for_each_row(lines, header, delimiter, [&](const auto& f, std::size_t n) {
    const std::string_view test = key_field(f[name_col], "Name", "test name", n);
    const std::string_view cycle = key_field(f[cycle_col], "Cycle", "cycle number", n);
    const double duration = duration_field(f[duration_col], "Duration", n);
    const std::string_view verdict = text::trim(f[verdict_col]);
    tcp::Verdict parsed;
    if (verdict == "1") {
      parsed = tcp::Verdict::failed;
    } else if (verdict == "0") {
      parsed = tcp::Verdict::passed;
    } else {
      throw DatasetError(n, "column 'Verdict': unknown verdict " + text::quote_for_message(f[verdict_col]) +
                                " (expected 1 = failed or 0 = passed)");
    }

    tcp::TestResult& result = cycles.add(cycle, n);
    result.test = std::string(test);
    result.verdict = parsed;
    result.duration = duration;
  });
  return std::move(cycles).finish(Format::retecs, rows);
}

}  // namespace qprio::replay::detail
