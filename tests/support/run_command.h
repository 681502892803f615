// Runs any command (a runner: pytest, npx jest, ctest, a GoogleTest binary) as a CI job would:
// argv, extra environment, working directory and a timeout in; exit status and output out.
// Safe from any thread (own temporary files).
#pragma once

#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

namespace qprio::testing {

struct CommandRun {
  int exit_code = -1;  // -1 when killed by a signal or by the timeout
  std::string out;
  std::string err;
};

// `env` entries are "NAME=value" (added) or "-NAME" (removed). QPRIO_SERVER, QPRIO_PROJECT,
// QPRIO_CYCLE, QPRIO_TOKEN, QPRIO_TIME_BUDGET, QPRIO_CHANGED_SINCE and the CI's change bases
// (GITHUB_BASE_REF, CI_MERGE_REQUEST_DIFF_BASE_SHA) are always removed from the inherited environment
// first, so only `env` sets them.
CommandRun run_command(const std::vector<std::string>& argv, const std::vector<std::string>& env = {},
                       const std::filesystem::path& cwd = {},
                       std::chrono::seconds timeout = std::chrono::seconds(300));

// Single-quoted for /bin/sh.
std::string shell_quote(const std::string& word);

}  // namespace qprio::testing
