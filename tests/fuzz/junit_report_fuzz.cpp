// Fuzzes the JUnit XML reader behind `qprio record` (reports are written by whatever the CI job ran).
// Contract: a report is read or refused with a ReportError naming the source; every duration read
// (final run, flaky and rerun attempts) is finite and non-negative.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "client/junit_report.h"
#include "tests/fuzz/fuzz_check.h"

using namespace qprio;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view xml(reinterpret_cast<const char*>(data), size);
  try {
    const client::JunitReport report = client::parse_junit_text(xml, "fuzz.xml");
    for (const client::JunitCase& c : report.cases) {
      FUZZ_CHECK(std::isfinite(c.duration) && c.duration >= 0.0);
      for (double d : c.flaky_failed_runs) FUZZ_CHECK(std::isfinite(d) && d >= 0.0);
      for (double d : c.rerun_failed_runs) FUZZ_CHECK(std::isfinite(d) && d >= 0.0);
    }
  } catch (const client::ReportError& e) {
    FUZZ_CHECK(std::string_view(e.what()).find("fuzz.xml") != std::string_view::npos);
  }
  return 0;
}
