// Where tests find the reference data, the fixtures and the built binaries.
// Pure functions; safe from any thread.
#pragma once

#include <filesystem>

namespace qprio::testing {

// ../shared beside the source tree. Fails the calling test (via ADD_FAILURE + throw) when missing,
// so a missing reference never passes silently.
std::filesystem::path shared_dir();
std::filesystem::path shared_file(const std::filesystem::path& relative);
std::filesystem::path fixtures_dir();
std::filesystem::path qpriod_binary();
std::filesystem::path qprio_binary();

}  // namespace qprio::testing
