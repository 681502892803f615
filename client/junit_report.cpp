#include "client/junit_report.h"

#include <glob.h>

#include <pugixml.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <regex>
#include <sstream>
#include <system_error>
#include <utility>

namespace qprio::client {

namespace fs = std::filesystem;

namespace {

bool all_digits(std::string_view text) {
  return !text.empty() && std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// "1,234,567" with correct groups of three (the first group 1 to 3 digits).
bool grouped_by(std::string_view text, char separator) {
  std::size_t start = 0;
  bool first = true;
  while (true) {
    const std::size_t sep = text.find(separator, start);
    const std::string_view group = text.substr(start, sep == std::string_view::npos ? std::string_view::npos : sep - start);
    if (!all_digits(group) || group.size() > 3 || (!first && group.size() != 3)) return false;
    if (sep == std::string_view::npos) return !first;
    first = false;
    start = sep + 1;
  }
}

std::string without(std::string_view text, char c) {
  std::string out;
  for (char ch : text)
    if (ch != c) out += ch;
  return out;
}

}  // namespace

// The forms runners write: plain decimals and exponents ("0.012", "1e-3"); English grouping with a
// dot ("3,000.5", old Surefire under some locales); a decimal comma ("1,5", Surefire under locales
// that write one, also "1.234,5" with dot groups). A comma alone between digits is a decimal comma:
// "1,5" is 1.5 s, never 15 s. Anything else is not a time.
std::optional<double> parse_junit_seconds(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.remove_suffix(1);
  if (text.empty()) return std::nullopt;
  const std::size_t comma = text.find(',');
  std::string plain;
  if (comma == std::string_view::npos) {
    plain = std::string(text);
  } else {
    const std::size_t last_comma = text.rfind(',');
    const std::size_t dot = text.find('.');
    if (dot != std::string_view::npos && dot > last_comma) {
      // "3,000.5": commas group the integer part.
      if (!grouped_by(text.substr(0, dot), ',') || !all_digits(text.substr(dot + 1))) return std::nullopt;
      plain = without(text.substr(0, dot), ',') + "." + std::string(text.substr(dot + 1));
    } else if (comma != last_comma) {
      return std::nullopt;  // "1,2,3" without a decimal dot: no locale writes that
    } else {
      // "1,5" or "1.234,5": the comma is the decimal separator, dots (if any) group.
      const std::string_view integer = text.substr(0, comma);
      const std::string_view fraction = text.substr(comma + 1);
      if (!all_digits(fraction)) return std::nullopt;
      if (integer.find('.') != std::string_view::npos) {
        if (!grouped_by(integer, '.')) return std::nullopt;
      } else if (!all_digits(integer)) {
        return std::nullopt;
      }
      plain = without(integer, '.') + "." + std::string(fraction);
    }
  }
  // strtod also takes "inf", "nan" and hexadecimal floats: only decimal text is a time.
  if (plain.find_first_not_of("0123456789.eE+-") != std::string::npos) return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(plain.c_str(), &end);
  if (end != plain.c_str() + plain.size() || errno != 0 || !std::isfinite(value) || value < 0.0) return std::nullopt;
  return value;
}

namespace {

// A time attribute: absent is 0 s silently (many runners omit it); present but unreadable is 0 s
// with a warning naming the file, the test and the text, so a report never loses time unnoticed.
double case_seconds(const pugi::xml_attribute& attribute, const std::string& test, const std::string& source,
                    std::vector<std::string>& warnings) {
  if (!attribute) return 0.0;
  if (auto seconds = parse_junit_seconds(attribute.as_string())) return *seconds;
  warnings.push_back(source + ": test '" + test + "' has time=\"" + attribute.as_string() +
                     "\", which is not a number of seconds; recorded as 0");
  return 0.0;
}

std::pair<std::size_t, std::size_t> line_and_column(std::string_view text, std::ptrdiff_t offset) {
  const std::size_t end = std::min(text.size(), static_cast<std::size_t>(std::max<std::ptrdiff_t>(offset, 0)));
  std::size_t line = 1, column = 1;
  for (std::size_t i = 0; i < end; ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return {line, column};
}

bool is_named(const pugi::xml_node& node, const char* name) { return std::strcmp(node.name(), name) == 0; }

JunitCase read_case(const pugi::xml_node& node, const std::string& source, std::vector<std::string>& warnings) {
  JunitCase c;
  c.identity.name = node.attribute("name").as_string();
  c.identity.classname = node.attribute("classname").as_string();
  c.identity.file = node.attribute("file").as_string();
  if (c.identity.name.empty())
    throw ReportError(source + ": a <testcase> has no name attribute (at byte " +
                      std::to_string(node.offset_debug()) + ")");
  c.duration = case_seconds(node.attribute("time"), c.identity.name, source, warnings);

  bool failure = false, error = false, skipped = false;
  for (const pugi::xml_node& child : node.children()) {
    if (child.type() != pugi::node_element) continue;
    if (is_named(child, "failure")) {
      failure = true;
    } else if (is_named(child, "error")) {
      error = true;
    } else if (is_named(child, "skipped")) {
      skipped = true;
    } else if (is_named(child, "flakyFailure") || is_named(child, "flakyError")) {
      c.flaky_failed_runs.push_back(case_seconds(child.attribute("time"), c.identity.name, source, warnings));
    } else if (is_named(child, "rerunFailure") || is_named(child, "rerunError")) {
      c.rerun_failed_runs.push_back(case_seconds(child.attribute("time"), c.identity.name, source, warnings));
      (is_named(child, "rerunError") ? error : failure) = true;
    }
  }
  const std::string_view status = node.attribute("status").as_string();
  const std::string_view result = node.attribute("result").as_string();
  // GoogleTest: notrun/suppressed = DISABLED_, result skipped = GTEST_SKIP; ctest: disabled, notrun.
  if (status == "notrun" || status == "disabled" || result == "suppressed" || result == "skipped") skipped = true;

  if (error) {
    c.verdict = tcp::Verdict::error;
  } else if (failure) {
    c.verdict = tcp::Verdict::failed;
  } else if (skipped) {
    c.verdict = tcp::Verdict::skipped;
  } else {
    c.verdict = tcp::Verdict::passed;
    c.flaky = !c.flaky_failed_runs.empty();
  }
  if (c.verdict != tcp::Verdict::passed) c.flaky_failed_runs.clear();
  return c;
}

bool has_glob_characters(std::string_view text) { return text.find_first_of("*?[") != std::string_view::npos; }

std::string glob_to_regex(std::string_view pattern) {
  std::string out;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    const char c = pattern[i];
    if (c == '*') {
      if (i + 1 < pattern.size() && pattern[i + 1] == '*') {
        ++i;
        if (i + 1 < pattern.size() && pattern[i + 1] == '/') {
          ++i;
          out += "(?:.*/)?";
        } else {
          out += ".*";
        }
      } else {
        out += "[^/]*";
      }
    } else if (c == '?') {
      out += "[^/]";
    } else if (c == '[') {
      const std::size_t close = pattern.find(']', i + 2);
      if (close == std::string_view::npos) {
        out += "\\[";
        continue;
      }
      std::string set(pattern.substr(i + 1, close - i - 1));
      if (!set.empty() && set.front() == '!') set.front() = '^';
      for (std::size_t k = 0; k < set.size(); ++k)
        if (set[k] == '\\' || (set[k] == '[' )) set.insert(k++, 1, '\\');
      out += "[" + set + "]";
      i = close;
    } else {
      if (std::strchr("\\^$.|+(){}]", c) != nullptr) out += '\\';
      out += c;
    }
  }
  return out;
}

// A directory that cannot be walked completely would leave reports out of the cycle without a word;
// posting that partial cycle makes the complete retry a 409. So it is an error naming the place.
ReportWalkError walk_error(const std::string& argument, const fs::path& where, const std::error_code& ec) {
  return ReportWalkError(argument + ": cannot read every report below it: " + where.string() + ": " + ec.message());
}

// ** needs a directory walk; glob(3) does everything else.
std::vector<fs::path> expand_recursive_glob(const std::string& pattern) {
  std::string base;
  std::size_t pos = 0;
  while (true) {
    const std::size_t slash = pattern.find('/', pos);
    if (slash == std::string::npos) break;
    const std::string_view component(pattern.data() + pos, slash - pos);
    if (has_glob_characters(component)) break;
    base = pattern.substr(0, slash);
    pos = slash + 1;
  }
  const bool absolute = !pattern.empty() && pattern.front() == '/';
  const fs::path walk_root = base.empty() ? (absolute ? fs::path("/") : fs::path(".")) : fs::path(base);
  const std::regex matcher(glob_to_regex(pattern));
  std::vector<fs::path> found;
  std::error_code ec;
  if (!fs::is_directory(walk_root, ec)) return found;
  fs::path last = walk_root;
  for (fs::recursive_directory_iterator it(walk_root, ec), end; !ec && it != end; it.increment(ec)) {
    last = it->path();
    if (!it->is_regular_file(ec)) {
      if (ec) throw walk_error(pattern, it->path(), ec);
      continue;
    }
    std::string candidate = it->path().generic_string();
    if (base.empty() && !absolute && candidate.starts_with("./")) candidate.erase(0, 2);
    if (std::regex_match(candidate, matcher)) found.emplace_back(candidate);
  }
  if (ec) throw walk_error(pattern, last, ec);
  return found;
}

std::vector<fs::path> expand_plain_glob(const std::string& pattern) {
  std::vector<fs::path> found;
  glob_t matches{};
  // GLOB_ERR: a directory that cannot be read stops the expansion instead of being left out silently.
  // glob(3) takes a plain function, so the failing directory comes back through a thread_local.
  static thread_local std::string failed_path;
  static thread_local int failed_errno = 0;
  failed_path.clear();
  failed_errno = 0;
  const auto on_error = [](const char* path, int error) -> int {
    failed_path = path;
    failed_errno = error;
    return 1;
  };
  const int rc = ::glob(pattern.c_str(), GLOB_NOSORT | GLOB_ERR, on_error, &matches);
  if (rc == GLOB_ABORTED) {
    ::globfree(&matches);
    throw ReportWalkError(pattern + ": cannot read every report it names: " + failed_path + ": " +
                          std::strerror(failed_errno));
  }
  if (rc == 0) {
    for (std::size_t i = 0; i < matches.gl_pathc; ++i) {
      std::error_code ec;
      if (fs::is_regular_file(matches.gl_pathv[i], ec)) found.emplace_back(matches.gl_pathv[i]);
    }
  }
  ::globfree(&matches);
  return found;
}

}  // namespace

JunitReport parse_junit_text(std::string_view xml, const std::string& source) {
  pugi::xml_document doc;
  // parse_doctype keeps a DOCTYPE as a node so it can be refused; pugixml never loads external
  // entities or expands user-defined ones, and refusing the DTD leaves no way to declare any.
  const pugi::xml_parse_result parsed =
      doc.load_buffer(xml.data(), xml.size(), pugi::parse_default | pugi::parse_doctype);
  if (!parsed) {
    const auto [line, column] = line_and_column(xml, parsed.offset);
    throw ReportError(source + ": malformed XML at line " + std::to_string(line) + ", column " +
                      std::to_string(column) + ": " + parsed.description());
  }
  for (const pugi::xml_node& node : doc.children()) {
    if (node.type() == pugi::node_doctype)
      throw ReportError(source + ": refusing a report with a DOCTYPE declaration (DTDs and entities are not processed)");
  }
  const pugi::xml_node root = doc.document_element();
  if (!is_named(root, "testsuites") && !is_named(root, "testsuite"))
    throw ReportError(source + ": not a JUnit report: the root element is <" + std::string(root.name()) +
                      ">, expected <testsuites> or <testsuite>");

  JunitReport report;
  report.source = source;
  // Explicit stack in document order: nesting depth comes from the file, so it must not become
  // recursion depth.
  std::vector<pugi::xml_node> pending{root};
  while (!pending.empty()) {
    const pugi::xml_node node = pending.back();
    pending.pop_back();
    if (is_named(node, "testcase")) {
      report.cases.push_back(read_case(node, source, report.warnings));
      continue;
    }
    if (is_named(node, "testsuite") && std::strcmp(node.attribute("name").as_string(), "pytest") == 0)
      report.written_by_pytest = true;
    const std::size_t first = pending.size();
    for (const pugi::xml_node& child : node.children()) {
      if (child.type() == pugi::node_element &&
          (is_named(child, "testcase") || is_named(child, "testsuite") || is_named(child, "testsuites")))
        pending.push_back(child);
    }
    std::reverse(pending.begin() + static_cast<std::ptrdiff_t>(first), pending.end());
  }
  return report;
}

JunitReport parse_junit_file(const fs::path& path) {
  const std::string source = path.string();
  std::error_code ec;
  if (!fs::exists(path, ec)) throw ReportError(source + ": no such file");
  if (!fs::is_regular_file(path, ec)) throw ReportError(source + ": not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ReportError(source + ": cannot open: " + std::strerror(errno));
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw ReportError(source + ": read error");
  const std::string text = std::move(buffer).str();
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) throw ReportError(source + ": empty file, not a JUnit report");
  return parse_junit_text(text, source);
}

std::vector<fs::path> expand_report_argument(const std::string& argument) {
  std::error_code ec;
  std::vector<fs::path> found;
  if (fs::is_regular_file(argument, ec)) {
    found.emplace_back(argument);
  } else if (fs::is_directory(argument, ec)) {
    // The entry the walk stood on when it failed: a directory it could not open names itself.
    fs::path last = argument;
    fs::recursive_directory_iterator it(argument, ec);
    for (const fs::recursive_directory_iterator end; !ec && it != end; it.increment(ec)) {
      last = it->path();
      const bool regular = it->is_regular_file(ec);
      if (ec) throw walk_error(argument, last, ec);
      if (regular && it->path().extension() == ".xml") found.push_back(it->path());
    }
    if (ec) throw walk_error(argument, last, ec);
    if (found.empty()) throw ReportError(argument + ": directory holds no *.xml report");
  } else if (has_glob_characters(argument)) {
    found = argument.find("**") != std::string::npos ? expand_recursive_glob(argument) : expand_plain_glob(argument);
    if (found.empty()) throw ReportError(argument + ": no report file matches this pattern");
  } else {
    throw ReportError(argument + ": no such file or directory");
  }
  std::sort(found.begin(), found.end());
  found.erase(std::unique(found.begin(), found.end()), found.end());
  return found;
}

}  // namespace qprio::client
