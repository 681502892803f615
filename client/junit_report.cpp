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

// Seconds from a time attribute; Surefire has written "1,234.5" under some locales.
double parse_seconds(const char* text) {
  if (text == nullptr || *text == '\0') return 0.0;
  std::string cleaned;
  for (const char* p = text; *p != '\0'; ++p)
    if (*p != ',') cleaned += *p;
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(cleaned.c_str(), &end);
  if (end == cleaned.c_str() || errno != 0 || !std::isfinite(value) || value < 0.0) return 0.0;
  return value;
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

JunitCase read_case(const pugi::xml_node& node, const std::string& source) {
  JunitCase c;
  c.identity.name = node.attribute("name").as_string();
  c.identity.classname = node.attribute("classname").as_string();
  c.identity.file = node.attribute("file").as_string();
  if (c.identity.name.empty())
    throw ReportError(source + ": a <testcase> has no name attribute (at byte " +
                      std::to_string(node.offset_debug()) + ")");
  c.duration = parse_seconds(node.attribute("time").as_string(nullptr));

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
      c.flaky_failed_runs.push_back(parse_seconds(child.attribute("time").as_string(nullptr)));
    } else if (is_named(child, "rerunFailure") || is_named(child, "rerunError")) {
      c.rerun_failed_runs.push_back(parse_seconds(child.attribute("time").as_string(nullptr)));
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
  for (fs::recursive_directory_iterator it(walk_root, fs::directory_options::skip_permission_denied, ec), end;
       it != end; it.increment(ec)) {
    if (ec) break;
    if (!it->is_regular_file(ec)) continue;
    std::string candidate = it->path().generic_string();
    if (base.empty() && !absolute && candidate.starts_with("./")) candidate.erase(0, 2);
    if (std::regex_match(candidate, matcher)) found.emplace_back(candidate);
  }
  return found;
}

std::vector<fs::path> expand_plain_glob(const std::string& pattern) {
  std::vector<fs::path> found;
  glob_t matches{};
  if (::glob(pattern.c_str(), GLOB_NOSORT, nullptr, &matches) == 0) {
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
      report.cases.push_back(read_case(node, source));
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
    for (fs::recursive_directory_iterator it(argument, fs::directory_options::skip_permission_denied, ec), end;
         it != end; it.increment(ec)) {
      if (ec) break;
      if (it->is_regular_file(ec) && it->path().extension() == ".xml") found.push_back(it->path());
    }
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
