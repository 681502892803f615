// Test ids: how a JUnit test case becomes the one name qprio stores, and how stored names map back
// to what a runner accepts on its command line. Pure functions; safe from any thread.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

namespace qprio::client {

// The naming scheme of a project's test ids; `record` and `prioritize` must use the same one.
//  canonical: classname + "." + name, or name alone when classname is empty or equals name
//  pytest:    the pytest node id, e.g. tests/test_io.py::TestRead::test_one[a-1]
//  gtest:     Suite.Case, always joined (TEST(Widget, Widget) is Widget.Widget)
//  ctest:     the test case name alone (ctest's own test name; also go test's function name)
enum class IdFormat { canonical, pytest, gtest, ctest };

// The one name <-> value table (also what CLI11 validates --id-format against).
const std::vector<std::pair<std::string, IdFormat>>& id_format_names();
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
// tell for sure where the module path ends. `record` and `prioritize` pass none (an empty
// predicate): their ids must not depend on the directory they run in; tests pass their own.
using FileExists = std::function<bool(const std::string& relative_path)>;
FileExists file_exists_under(std::string root);

// gtest_discover_tests names a value-parameterised test "Suite/Fixture.Test/0  # GetParam() = ..."
// (and a typed one "...  # TypeParam = ..."); the comment can hold pointer bytes that change with
// every link, so ids drop it: "Suite/Fixture.Test/0".
std::string strip_gtest_param_comment(std::string_view name);

std::string make_test_id(IdFormat format, const CaseIdentity& identity, const FileExists& exists);

// CMake 3.25's gtest_discover_tests (without NO_PRETTY_VALUES) names a value-parameterised test after
// its printed value, and GoogleTest prints a struct as raw bytes: "Values/Param.Positive/40-byte
// object <B7-30 E5-6E ...>", pointer bytes that change with every link (and ASLR). The id replaces
// the bytes with the test's position among the tests of that same name, in the order given (ctest's
// test number order, which `ctest -N` and `--output-junit` both use): ".../40-byte object #1".
// One instance per list or report; not thread-safe.
class CtestIdNormalizer {
 public:
  std::string operator()(std::string_view ctest_name);
  // True when `ctest_name` carries such a byte dump.
  static bool has_byte_dump(std::string_view ctest_name);

 private:
  std::unordered_map<std::string, int> seen_;
};

// pytest node id of a dotted pytest classname plus a test name, e.g. ("tests.test_io.TestRead",
// "test_one[x]") -> "tests/test_io.py::TestRead::test_one[x]". The module is the longest dotted
// prefix naming an existing .py file when `exists` is given; otherwise (and when none exists) the
// trailing components that start with "Test" are classes (pytest collects classes named Test* by
// default) and the rest is the module path, so "tests.Widget_test" is tests/Widget_test.py.
std::string pytest_node_id(std::string_view classname, std::string_view name, const FileExists& exists);

// Splits a canonical id into (classname, name) at the last '.' before any parameter bracket,
// so "mod.TestA.test_x[1.5]" -> ("mod.TestA", "test_x[1.5]"). No '.' -> ("", id).
std::pair<std::string, std::string> split_canonical_id(std::string_view id);

}  // namespace qprio::client
