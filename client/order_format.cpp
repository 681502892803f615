#include "client/order_format.h"

#include <algorithm>
#include <cstring>
#include <unordered_map>
#include <vector>

namespace qprio::client {

const std::vector<std::pair<std::string, OrderFormat>>& order_format_names() {
  static const std::vector<std::pair<std::string, OrderFormat>> names = {
      {"lines", OrderFormat::lines},           {"json", OrderFormat::json},
      {"gtest-filter", OrderFormat::gtest_filter}, {"ctest-regex", OrderFormat::ctest_regex},
      {"pytest", OrderFormat::pytest},
      {"maven", OrderFormat::maven}};
  return names;
}

std::optional<OrderFormat> parse_order_format(std::string_view text) noexcept {
  for (const auto& [name, format] : order_format_names())
    if (name == text) return format;
  return std::nullopt;
}

std::string ctest_regex(std::span<const std::string> names) {
  if (names.empty()) return {};
  std::string out = "^(";
  bool first = true;
  const auto escaped = [&out](std::string_view text) {
    for (const char c : text) {
      // The characters special to CMake's regex or ECMAScript; both read "\c" as a literal c.
      if (std::strchr("\\^$.|?*+()[]{}", c) != nullptr) out += '\\';
      out += c;
    }
  };
  for (const std::string& name : names) {
    if (!first) out += '|';
    first = false;
    // A stable id of a value-parameterised test (".../40-byte object #2", see CtestIdNormalizer) that
    // was not mapped back to ctest's current name: match every byte dump of that test (more, never
    // fewer tests than asked for).
    const std::size_t hash = name.rfind("-byte object #");
    if (hash != std::string::npos && hash + 14 < name.size() &&
        name.find_first_not_of("0123456789", hash + 14) == std::string::npos) {
      escaped(std::string_view(name).substr(0, hash + 12));
      out += " <[-0-9A-F ]*>";
      continue;
    }
    escaped(name);
  }
  out += ")$";
  return out;
}

bool ctest_regex_fits_cmake(std::span<const std::string> names) {
  constexpr std::size_t kProgramLimit = 60000;  // measured: 65,535 bytes; names cost length + ~7
  std::size_t size = 32;
  for (const std::string& name : names) {
    size += name.size() + 7;
    if (size > kProgramLimit) return false;
  }
  return true;
}

std::string gtest_filter(std::span<const std::string> names) {
  std::string out;
  for (const std::string& name : names) {
    if (!out.empty()) out += ':';
    out += name;
  }
  return out;
}

bool gtest_filter_fits_argument(std::span<const std::string> names) {
  constexpr std::size_t kArgumentLimit = 131072 - 64;  // MAX_ARG_STRLEN, less "--gtest_filter=" and margin
  std::size_t size = 0;
  for (const std::string& name : names) {
    size += name.size() + 1;
    if (size > kArgumentLimit) return false;
  }
  return true;
}

std::string plain_lines(std::span<const std::string> ids) {
  std::string out;
  for (const std::string& id : ids) {
    out += id;
    out += '\n';
  }
  return out;
}

std::string pytest_lines(std::span<const std::string> ids, IdFormat ids_format, const FileExists& exists) {
  std::string out;
  for (const std::string& id : ids) {
    // Node ids already hold "::"; a canonical id never does (pytest's mangling turns it into '.').
    if (ids_format == IdFormat::pytest || id.find("::") != std::string::npos) {
      out += id;
    } else {
      const auto [classname, name] = split_canonical_id(id);
      out += pytest_node_id(classname, name, exists);
    }
    out += '\n';
  }
  return out;
}

std::string maven_selector(std::span<const std::string> ids) {
  std::vector<std::string> classes;
  std::vector<std::vector<std::string>> methods;
  std::unordered_map<std::string, std::size_t> index;
  for (const std::string& id : ids) {
    auto [classname, name] = split_canonical_id(id);
    if (classname.empty()) std::swap(classname, name);  // a bare class name selects the whole class
    const std::size_t params = name.find_first_of("[(");
    if (params != std::string::npos) name.resize(params);
    auto [it, inserted] = index.try_emplace(classname, classes.size());
    if (inserted) {
      classes.push_back(classname);
      methods.emplace_back();
    }
    std::vector<std::string>& list = methods[it->second];
    if (!name.empty() && std::find(list.begin(), list.end(), name) == list.end()) list.push_back(name);
  }
  std::string out;
  for (std::size_t i = 0; i < classes.size(); ++i) {
    if (i > 0) out += ',';
    std::string path = classes[i];
    for (char& c : path)
      if (c == '.') c = '/';
    out += path + ".java";
    if (methods[i].empty()) continue;
    out += '#';
    for (std::size_t m = 0; m < methods[i].size(); ++m) {
      if (m > 0) out += '+';
      out += methods[i][m];
    }
  }
  return out;
}

std::string render_order(OrderFormat format, std::span<const std::string> ids, IdFormat ids_format,
                         const FileExists& exists) {
  const auto line = [](std::string value) { return value.empty() ? value : value + '\n'; };
  switch (format) {
    case OrderFormat::lines:
    case OrderFormat::json:
      return plain_lines(ids);
    case OrderFormat::gtest_filter: return line(gtest_filter(ids));
    case OrderFormat::ctest_regex: return line(ctest_regex(ids));
    case OrderFormat::pytest: return pytest_lines(ids, ids_format, exists);
    case OrderFormat::maven: return line(maven_selector(ids));
  }
  return plain_lines(ids);
}

}  // namespace qprio::client
