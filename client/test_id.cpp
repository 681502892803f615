#include "client/test_id.h"

#include <cctype>
#include <filesystem>
#include <system_error>
#include <vector>

namespace qprio::client {

namespace {

std::vector<std::string> split_dots(std::string_view text) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = text.find('.', start);
    parts.emplace_back(text.substr(start, dot == std::string_view::npos ? std::string_view::npos : dot - start));
    if (dot == std::string_view::npos) break;
    start = dot + 1;
  }
  return parts;
}

std::string join(const std::vector<std::string>& parts, std::size_t from, std::size_t to, std::string_view sep) {
  std::string out;
  for (std::size_t i = from; i < to; ++i) {
    if (i > from) out += sep;
    out += parts[i];
  }
  return out;
}

// pytest collects classes by their name prefix (python_classes, default "Test"); modules by file name
// (test_*.py, *_test.py), which may start with any letter ("Widget_test.py").
bool looks_like_class(const std::string& s) { return s.starts_with("Test"); }

// pytest's own mangling of a file path into the classname prefix ("a/b.py" -> "a.b").
std::string mangle_pytest_path(std::string_view file) {
  std::string out(file);
  if (out.size() > 3 && out.ends_with(".py")) out.resize(out.size() - 3);
  for (char& c : out)
    if (c == '/' || c == '\\') c = '.';
  return out;
}

}  // namespace

const std::vector<std::pair<std::string, IdFormat>>& id_format_names() {
  static const std::vector<std::pair<std::string, IdFormat>> names = {
      {"canonical", IdFormat::canonical}, {"pytest", IdFormat::pytest}, {"gtest", IdFormat::gtest},
      {"ctest", IdFormat::ctest}};
  return names;
}

std::optional<IdFormat> parse_id_format(std::string_view text) noexcept {
  for (const auto& [name, format] : id_format_names())
    if (name == text) return format;
  return std::nullopt;
}

std::string_view to_string(IdFormat format) noexcept {
  for (const auto& [name, f] : id_format_names())
    if (f == format) return name;
  return "canonical";
}

FileExists file_exists_under(std::string root) {
  return [root = std::move(root)](const std::string& relative_path) {
    std::error_code ec;
    return std::filesystem::is_regular_file(std::filesystem::path(root) / relative_path, ec);
  };
}

std::string pytest_node_id(std::string_view classname, std::string_view name, const FileExists& exists) {
  if (classname.empty()) return std::string(name);
  const std::vector<std::string> parts = split_dots(classname);
  // The module ends after component `module_end - 1`.
  std::size_t module_end = 0;
  if (exists) {
    for (std::size_t end = parts.size(); end >= 1; --end) {
      if (exists(join(parts, 0, end, "/") + ".py")) {
        module_end = end;
        break;
      }
    }
  }
  if (module_end == 0) {
    module_end = parts.size();
    while (module_end > 1 && looks_like_class(parts[module_end - 1])) --module_end;
  }
  std::string id = join(parts, 0, module_end, "/") + ".py";
  for (std::size_t i = module_end; i < parts.size(); ++i) id += "::" + parts[i];
  id += "::";
  id += name;
  return id;
}

std::string strip_gtest_param_comment(std::string_view name) {
  for (const std::string_view marker : {std::string_view("  # GetParam() = "), std::string_view("  # TypeParam = ")}) {
    const std::size_t at = name.find(marker);
    if (at != std::string_view::npos) return std::string(name.substr(0, at));
  }
  return std::string(name);
}

std::string make_test_id(IdFormat format, const CaseIdentity& identity, const FileExists& exists) {
  const std::string& cls = identity.classname;
  const std::string& name = identity.name;
  switch (format) {
    case IdFormat::canonical:
      if (cls.empty() || cls == name) return name;
      return cls + "." + name;
    case IdFormat::gtest:
      if (cls.empty()) return strip_gtest_param_comment(name);
      return cls + "." + strip_gtest_param_comment(name);
    case IdFormat::ctest:
      return strip_gtest_param_comment(name);
    case IdFormat::pytest: {
      if (!identity.file.empty() && identity.file.ends_with(".py")) {
        // xunit1 names the file: the classes are what the classname adds after the mangled path.
        const std::string prefix = mangle_pytest_path(identity.file);
        std::string id = identity.file;
        if (cls.size() > prefix.size() && cls.starts_with(prefix) && cls[prefix.size()] == '.') {
          for (const std::string& part : split_dots(std::string_view(cls).substr(prefix.size() + 1)))
            id += "::" + part;
        }
        return id + "::" + name;
      }
      return pytest_node_id(cls, name, exists);
    }
  }
  return name;
}

namespace {

// Where "<N>-byte object <" starts its byte list; npos when the name does not end in such a dump.
std::size_t byte_dump_start(std::string_view name) {
  if (name.empty() || name.back() != '>') return std::string_view::npos;
  const std::size_t open = name.rfind("-byte object <");
  if (open == std::string_view::npos) return std::string_view::npos;
  const std::string_view bytes = name.substr(open + 14, name.size() - open - 15);
  for (const char c : bytes)
    if (!std::isxdigit(static_cast<unsigned char>(c)) && c != '-' && c != ' ') return std::string_view::npos;
  return open + 12;  // the space before '<'
}

}  // namespace

bool CtestIdNormalizer::has_byte_dump(std::string_view ctest_name) {
  return byte_dump_start(ctest_name) != std::string_view::npos;
}

std::string CtestIdNormalizer::operator()(std::string_view ctest_name) {
  std::string name = strip_gtest_param_comment(ctest_name);
  const std::size_t at = byte_dump_start(name);
  if (at == std::string::npos) return name;
  name.resize(at);
  const int k = ++seen_[name];
  name += " #";
  name += std::to_string(k);
  return name;
}

std::pair<std::string, std::string> split_canonical_id(std::string_view id) {
  const std::size_t params = id.find_first_of("[(");
  const std::string_view head = id.substr(0, params);
  const std::size_t dot = head.rfind('.');
  if (dot == std::string_view::npos) return {std::string(), std::string(id)};
  return {std::string(id.substr(0, dot)), std::string(id.substr(dot + 1))};
}

}  // namespace qprio::client
