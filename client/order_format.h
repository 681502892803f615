// Order formats: a ranked list of test ids rendered for the runner that consumes it
// (plain lines, GoogleTest filter, ctest regex, pytest node ids, Maven -Dtest value).
// Pure functions; safe from any thread.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "client/test_id.h"

namespace qprio::client {

enum class OrderFormat { lines, json, gtest_filter, ctest_regex, pytest, maven };

// The one name <-> value table (also what CLI11 validates --format against).
const std::vector<std::pair<std::string, OrderFormat>>& order_format_names();
std::optional<OrderFormat> parse_order_format(std::string_view text) noexcept;

// What `qprio prioritize` prints instead of an empty or impossible selection: `ctest -R ""` and an
// empty --gtest_filter run zero tests, these run every test.
inline constexpr const char* kCtestRunAll = ".";
inline constexpr const char* kGtestRunAll = "*";

// `^(a|b|c)$` with every regex metacharacter of each name escaped, so `ctest -R` (CMake's regex)
// and ECMAScript regexes match exactly these names. An id ".../N-byte object #k" (a
// value-parameterised test, see CtestIdNormalizer) matches that test with any byte dump. Empty
// list -> empty string (callers print kCtestRunAll instead: an empty -R runs nothing).
std::string ctest_regex(std::span<const std::string> names);

// CMake's regex compiler refuses programs over 64 KiB ("Expression too big") and ctest then runs
// no test at all; this estimates that size (a few bytes per alternative plus the name) with margin.
bool ctest_regex_fits_cmake(std::span<const std::string> names);

// Names joined with ':' for --gtest_filter. Empty list -> empty string (callers print kGtestRunAll
// instead: an empty filter runs nothing).
std::string gtest_filter(std::span<const std::string> names);

// Linux refuses a single command-line argument (or environment string) over 128 KiB
// (MAX_ARG_STRLEN): a longer --gtest_filter=... would not even start the binary.
bool gtest_filter_fits_argument(std::span<const std::string> names);

// One pytest node id per line; canonical ids are converted (see pytest_node_id).
std::string pytest_lines(std::span<const std::string> ids, IdFormat ids_format, const FileExists& exists);

// A -Dtest= value: path/to/Class.java#m1+m2,other/Class.java#m3, classes in first-appearance order,
// parameter suffixes ("(int)[1]", "[0]") dropped because Surefire selects methods by name.
std::string maven_selector(std::span<const std::string> ids);

// One id per line, each followed by '\n'.
std::string plain_lines(std::span<const std::string> ids);

// Every format but json (which is the server's answer and rendered by the caller). Ends with '\n'
// unless the list is empty.
std::string render_order(OrderFormat format, std::span<const std::string> ids, IdFormat ids_format,
                         const FileExists& exists);

}  // namespace qprio::client
