// Fuzzes the JSON Lines replay reader (one cycle's POST body with its changed files per line): parse_dataset
// with the format fixed, so every input reaches the reader's line and field checks. Contract: a file is read
// or refused with a DatasetError; a dataset read holds named tests with finite, non-negative durations,
// non-empty changed files and files, and its row count matches the results it holds.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/replay/dataset.h"
#include "core/tcp/change_set.h"
#include "tests/fuzz/fuzz_check.h"

using namespace qprio;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const replay::Dataset dataset = replay::parse_dataset(text, replay::Format::jsonl);
    FUZZ_CHECK(dataset.format == replay::Format::jsonl);
    std::size_t results = 0;
    for (const replay::Cycle& cycle : dataset.cycles) {
      results += cycle.results.size();
      for (const tcp::TestResult& r : cycle.results) {
        FUZZ_CHECK(!r.test.empty());
        FUZZ_CHECK(std::isfinite(r.duration) && r.duration >= 0.0);
      }
      for (const auto& f : cycle.changed_files) FUZZ_CHECK(!f.empty());
      // What the replay builds of the change must hold every file, once.
      const tcp::ChangeSet change(cycle.changed_files);
      FUZZ_CHECK(change.size() <= cycle.changed_files.size());
      for (const auto& f : cycle.changed_files) FUZZ_CHECK(change.contains(f));
    }
    FUZZ_CHECK(results == dataset.rows);
  } catch (const replay::DatasetError&) {
  }
  return 0;
}
