// Test ids: how a JUnit test case becomes the one name qprio stores, and how stored names map back
// to what a runner accepts on its command line. Pure functions; safe from any thread.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <string_view>

namespace qprio::client {

// The naming scheme of a project's test ids; `record` and `prioritize` must use the same one.
//  canonical: classname + "." + name, or name alone when classname is empty or equals name
//  pytest:    the pytest node id, e.g. tests/test_io.py::TestRead::test_one[a-1]
//  gtest:     Suite.Case, always joined (TEST(Widget, Widget) is Widget.Widget)
//  ctest:     the test case name alone (ctest's own test name; also go test's function name)
enum class IdFormat { canonical, pytest, gtest, ctest };

std::optional<IdFormat> parse_id_format(std::string_view text) noexcept;
std::string_view to_string(IdFormat format) noexcept;

// What a JUnit <testcase> says about its identity. `file` is pytest's xunit1 attribute (may be empty).
struct CaseIdentity {
  std::string classname;
  std::string name;
  std::string file;
};

// True when `relative_path` (e.g. "tests/test_io.py") names an existing file. pytest's JUnit
// classname is its node id with '/' and '::' both turned into '.', so only the file system can
// tell where the module path ends; tests pass their own predicate.
using FileExists = std::function<bool(const std::string& relative_path)>;
FileExists file_exists_under(std::string root);

std::string make_test_id(IdFormat format, const CaseIdentity& identity, const FileExists& exists);

// pytest node id of a dotted pytest classname plus a test name, e.g. ("tests.test_io.TestRead",
// "test_one[x]") -> "tests/test_io.py::TestRead::test_one[x]". The module is the longest dotted
// prefix naming an existing .py file; without one, the trailing components that start with an
// upper-case letter are classes (pytest collects classes named Test* by default).
std::string pytest_node_id(std::string_view classname, std::string_view name, const FileExists& exists);

// Splits a canonical id into (classname, name) at the last '.' before any parameter bracket,
// so "mod.TestA.test_x[1.5]" -> ("mod.TestA", "test_x[1.5]"). No '.' -> ("", id).
std::pair<std::string, std::string> split_canonical_id(std::string_view id);

}  // namespace qprio::client
