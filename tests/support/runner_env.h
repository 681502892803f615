// Helpers for the tests that drive real runners (pytest, Jest, ctest) against a real qpriod:
// a port nothing listens on, copying a fixture project, reading the order a fixture's hook logged,
// and a GET that returns JSON. Safe from any thread.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tests/support/daemon.h"

namespace qprio::testing {

// A loopback port that was free a moment ago (bound, then closed): connecting to it is refused.
int closed_port();

// Copies `from` (a fixture directory) to `to` recursively.
void copy_tree(const std::filesystem::path& from, const std::filesystem::path& to);

// The lines of `file` starting with `prefix`, with the prefix removed (missing file: none).
std::vector<std::string> log_lines(const std::filesystem::path& file, const std::string& prefix);

// GET `path` from the daemon; throws std::runtime_error unless the answer is 200 JSON.
nlohmann::json get_json(const Daemon& daemon, const std::string& path);

// The directory of the running test executable (for caches kept in the build tree).
std::filesystem::path executable_dir();

}  // namespace qprio::testing
