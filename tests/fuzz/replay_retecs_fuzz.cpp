// Fuzzes the RETECS / IOFROL (semicolon or comma) replay reader: parse_dataset with the format fixed, so every input
// reaches this reader's header and row checks. Contract: a file is read or refused with a
// DatasetError; a dataset read holds finite, non-negative durations and finite features, and its
// row count matches the results it holds.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/replay/dataset.h"
#include "tests/fuzz/fuzz_check.h"

using namespace qprio;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const replay::Dataset dataset = replay::parse_dataset(text, replay::Format::retecs);
    FUZZ_CHECK(dataset.format == replay::Format::retecs);
    std::size_t results = 0;
    for (const replay::Cycle& cycle : dataset.cycles) {
      FUZZ_CHECK(!cycle.results.empty());
      results += cycle.results.size();
      for (const tcp::TestResult& r : cycle.results) {
        FUZZ_CHECK(std::isfinite(r.duration) && r.duration >= 0.0);
        for (const auto& [name, value] : r.features) FUZZ_CHECK(std::isfinite(value));
      }
    }
    FUZZ_CHECK(results == dataset.rows);
  } catch (const replay::DatasetError&) {
  }
  return 0;
}
