// TestList: the test ids `qprio prioritize --tests-from` reads, one per line, and the lines that
// cannot be ids of the chosen --id-format (a runner's summary such as pytest --collect-only -q's
// "30 tests collected in 0.02s", blank lines), which are left out and named in one warning.
// Pure functions; safe from any thread.
#pragma once

#include <cstddef>
#include <istream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "client/test_id.h"

namespace qprio::client {

// Why `line` (already trimmed) cannot be an id of `format`, or nullopt when it can be one.
std::optional<std::string> why_not_a_test_id(std::string_view line, IdFormat format);

struct TestList {
  std::vector<std::string> tests;  // in the given order, repeats once
  std::size_t blank = 0;             // blank (or whitespace-only) lines left out
  std::size_t first_blank_line = 0;  // 1-based
  std::size_t rejected = 0;          // other lines left out: not an id of the format
  std::size_t first_rejected_line = 0;  // 1-based line number of the first of them
  std::string first_rejected_text;      // that line as read (CR dropped)
  std::string first_rejected_why;

  // The one warning line (without "qprio: warning: "), naming the first line that is not an id (else
  // the first blank one); empty when nothing was left out.
  std::string warning(std::string_view source, IdFormat format) const;
};

// One test per line; surrounding whitespace (CR included) trimmed, repeats kept once. gtest ids
// lose gtest_discover_tests' "  # GetParam() = ..." comment, which holds bytes that change with every link.
TestList read_test_list(std::istream& in, IdFormat format);

}  // namespace qprio::client
