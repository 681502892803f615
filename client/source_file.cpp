#include "client/source_file.h"

#include <system_error>
#include <utility>

#include "client/changed_files.h"

namespace qprio::client {

namespace fs = std::filesystem;

namespace {

// `path` relative to `base` when it lies below it (both absolute and normal); empty otherwise.
std::string below(const fs::path& path, const fs::path& base) {
  const fs::path rel = path.lexically_relative(base);
  if (rel.empty() || rel == "." || *rel.begin() == "..") return {};
  return rel.generic_string();
}

// "/repo/" is "/repo": a trailing separator is an empty last element that no path below it shares.
fs::path normal_dir(const fs::path& dir) {
  fs::path normal = dir.lexically_normal();
  if (!normal.has_filename() && normal.has_relative_path()) normal = normal.parent_path();
  return normal;
}

}  // namespace

RepositoryPaths::RepositoryPaths(std::optional<fs::path> top_level, fs::path working_dir)
    : top_level_(std::move(top_level)), working_dir_(normal_dir(working_dir)) {
  if (top_level_) top_level_ = normal_dir(*top_level_);
}

std::string RepositoryPaths::relative(std::string_view reported) const {
  if (reported.empty()) return {};
  std::string out;
  const fs::path path = fs::path(reported).lexically_normal();
  if (path.is_absolute()) {
    const fs::path& base = top_level_ ? *top_level_ : working_dir_;
    out = below(path, base);
    if (out.empty()) {
      // git names the top level by its real path; the runner may have seen it through a symlink.
      std::error_code ec;
      const fs::path real = fs::weakly_canonical(path, ec);
      if (!ec) out = below(real, base);
    }
  } else if (!path.empty() && path != "." && *path.begin() != "..") {
    out = path.generic_string();
  }
  if (out.size() > kMaxChangedFileBytes || !is_valid_utf8(out)) return {};
  return out;
}

}  // namespace qprio::client
