// RepositoryPaths: a test's source file as a runner reports it (JUnit's `file` attribute) turned into
// the repository-relative path qpriod matches against a change's files. pytest writes it relative to
// its rootdir, GoogleTest as the compiler saw it (absolute under CMake), jest-junit absolute.
// Immutable after construction; safe from any thread.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace qprio::client {

class RepositoryPaths {
 public:
  // `top_level`: the checkout's top level (git_top_level), nullopt outside a checkout;
  // `working_dir`: where the command runs, the base of absolute paths when there is no checkout.
  RepositoryPaths(std::optional<std::filesystem::path> top_level, std::filesystem::path working_dir);

  // An absolute path below the top level (else below the working directory) relative to it; a
  // relative one as given, normalised ("./a/../b.py" is "b.py"). Empty when it names nothing inside:
  // absolute elsewhere, or a relative path leaving its base ("../src/x.cc" from a build directory),
  // or longer than qpriod takes (4,096 bytes), or not valid UTF-8. '/' separators.
  std::string relative(std::string_view reported) const;

 private:
  std::optional<std::filesystem::path> top_level_;
  std::filesystem::path working_dir_;
};

}  // namespace qprio::client
