#include "client/test_list.h"

#include <regex>
#include <unordered_set>

namespace qprio::client {

namespace {

// Summary lines runners print around their lists: pytest's "30 tests collected in 0.02s", "no tests
// ran", "=== 2 warnings in 0.1s ===" and "-- Docs: ..."; ctest -N's "Total Tests: 30". No test of any
// format is named like that in practice, and sending one only makes qpriod rank a test that never runs.
bool is_runner_summary(std::string_view line) {
  static const std::regex summary(
      R"(^(\d+(/\d+)? tests? (collected|selected|deselected|ran)\b.*|no tests ran\b.*|=+( .*)? =+|-- Docs: .*|Total Tests: \d+)$)",
      std::regex::ECMAScript | std::regex::optimize);
  return std::regex_match(line.begin(), line.end(), summary);
}

}  // namespace

std::optional<std::string> why_not_a_test_id(std::string_view line, IdFormat format) {
  if (line.empty()) return std::string("a blank line");
  if (is_runner_summary(line)) return std::string("a runner's summary line, not a test");
  switch (format) {
    case IdFormat::pytest: {
      // A node id names a test inside a module ("path.py::test"), or a module on its own (a file
      // that failed to import is recorded under its path).
      const bool node = line.find("::") != std::string_view::npos;
      const bool module = line.size() > 3 && line.substr(line.size() - 3) == ".py" &&
                          line.find(' ') == std::string_view::npos;
      if (!node && !module) return std::string("not a pytest node id (path.py::test)");
      break;
    }
    case IdFormat::gtest:
      // Suite.Case: identifiers, '/' and digits of parameterised tests; never a blank.
      if (line.find('.') == std::string_view::npos || line.find_first_of(" \t") != std::string_view::npos)
        return std::string("not a GoogleTest id (Suite.Case)");
      break;
    case IdFormat::canonical:
    case IdFormat::ctest:
      break;  // names may hold blanks and any punctuation
  }
  return std::nullopt;
}

std::string TestList::warning(std::string_view source, IdFormat format) const {
  if (rejected == 0 && blank == 0) return {};
  std::string text(source);
  if (rejected > 0) {
    text += " line ";
    text += std::to_string(first_rejected_line);
    text += " (\"";
    text += first_rejected_text.substr(0, 120);
    text += "\") cannot be a test id of --id-format ";
    text += to_string(format);
    text += ": ";
    text += first_rejected_why;
    if (rejected > 1) {
      text += "; ";
      text += std::to_string(rejected - 1);
      text += " more such lines";
    }
    if (blank > 0) text += "; and ";
  } else {
    text += ": ";
  }
  if (blank > 0) {
    text += std::to_string(blank);
    text += blank == 1 ? " blank line (line " : " blank lines (first: line ";
    text += std::to_string(first_blank_line);
    text += ')';
  }
  text += "; not sent";
  return text;
}

TestList read_test_list(std::istream& in, IdFormat format) {
  TestList list;
  std::unordered_set<std::string> seen;
  std::string line;
  for (std::size_t number = 1; std::getline(in, line); ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::size_t first = line.find_first_not_of(" \t\r");
    std::string test;
    if (first != std::string::npos) {
      const std::size_t last = line.find_last_not_of(" \t\r");
      test = line.substr(first, last - first + 1);
      if (format == IdFormat::gtest) test = strip_gtest_param_comment(test);
    }
    if (test.empty()) {
      if (list.blank++ == 0) list.first_blank_line = number;
      continue;
    }
    if (const auto why = why_not_a_test_id(test, format)) {
      if (list.rejected++ == 0) {
        list.first_rejected_line = number;
        list.first_rejected_text = line;
        list.first_rejected_why = *why;
      }
      continue;
    }
    if (seen.insert(test).second) list.tests.push_back(std::move(test));
  }
  return list;
}

}  // namespace qprio::client
