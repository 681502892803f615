// The contract every delimited-text replay reader is fuzzed against (csv, tp_rl, retecs), in one place: a
// file is read or refused with a DatasetError; a dataset read has the format asked for, no empty cycle,
// finite non-negative durations and finite features, and a row count equal to the results it holds.
// Stateless; called once per fuzz input.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/replay/dataset.h"
#include "tests/fuzz/fuzz_check.h"

namespace qprio::fuzz {

inline void check_dataset_reader(const std::uint8_t* data, std::size_t size, replay::Format format) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const replay::Dataset dataset = replay::parse_dataset(text, format);
    FUZZ_CHECK(dataset.format == format);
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
    // A refusal is an answer: the reader named what it could not read.
  }
}

}  // namespace qprio::fuzz
