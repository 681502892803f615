// Dataset: a CI history read from a file, as cycles of raw test results in file order.
// Plain values; the readers are pure functions (thread-safe) that throw DatasetError on malformed input.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/replay/dataset_error.h"
#include "core/replay/format.h"
#include "core/tcp/result.h"

namespace qprio::replay {

struct Cycle {
  std::string id;              // the file's cycle key (commit SHA, cycle number, ...)
  std::size_t first_line = 0;  // 1-based line of the cycle's first row
  std::vector<tcp::TestResult> results;  // rows in file order, retries not merged
  // The files the cycle's change touched, as the file gives them (jsonl only; empty elsewhere).
  std::vector<std::string> changed_files;
};

struct Dataset {
  Format format = Format::automatic;  // the concrete format that was read
  std::vector<Cycle> cycles;          // ordered by each cycle's first row in the file
  std::size_t rows = 0;               // data rows (header excluded)
};

// Parses file contents. `format` may be `automatic`. Rows of one cycle need not be contiguous:
// a cycle sits where its first row is, and later rows with the same key join it.
Dataset parse_dataset(std::string_view text, Format format);

// Reads and parses a file, gzip-compressed or plain (told apart by gzip's magic bytes, so any format may be
// compressed); a missing or unreadable file, or a corrupt gzip stream, is a DatasetError with line 0
// (its message does not repeat the path: callers prefix it).
Dataset read_dataset(const std::filesystem::path& path, Format format);

}  // namespace qprio::replay
