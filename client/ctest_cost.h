// ctest's cost data file (build/Testing/Temporary/CTestCostData.txt), merged rather than overwritten.
// ctest reads and rewrites it itself: one "NAME RUNS COST" line per test, then a line "---" and the
// names of the tests that failed in the last run. `ctest -j N` starts the previously failed tests
// first, then the others by decreasing cost; serial ctest (CMake 3.25) ignores the file and runs in
// declaration order. Pure text functions plus one file writer; safe from any thread.
#pragma once

#include <span>
#include <string>
#include <vector>

namespace qprio::client {

struct CostMerge {
  std::string text;                      // the new file content
  std::vector<std::string> unorderable;  // names ctest cannot read back from the file (blank inside)
};

// The existing file content (may be empty) with every test of `order` given a cost that makes ctest
// start it in that order (first = highest); the RUNS of known tests and every other line, the failed
// section included, are kept.
CostMerge merge_ctest_cost(const std::string& existing, std::span<const std::string> order);

// Reads `path` (missing = empty), merges, writes it atomically (temporary file + rename), creating
// the directory. Throws std::runtime_error naming the path when it cannot.
CostMerge write_ctest_cost_file(const std::string& path, std::span<const std::string> order);

}  // namespace qprio::client
