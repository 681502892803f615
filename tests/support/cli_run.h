// Runs the built qprio CLI as a CI job would: arguments, stdin text, extra environment and a
// working directory in; exit status, stdout and stderr out. Safe from any thread (own temp files).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace qprio::testing {

struct CliRun {
  int exit_code = -1;  // -1 when killed by a signal
  std::string out;
  std::string err;
};

// QPRIO_SERVER, QPRIO_PROJECT, QPRIO_TOKEN, QPRIO_CHANGED_SINCE and the subset variables (QPRIO_TIME_BUDGET,
// QPRIO_CONFIDENCE, QPRIO_FULL_EVERY, QPRIO_FULL) are removed from the inherited
// environment, so only `env` ("NAME=value" entries) sets them.
CliRun run_qprio(const std::vector<std::string>& args, const std::string& stdin_text = {},
                 const std::vector<std::string>& env = {}, const std::filesystem::path& cwd = {});

}  // namespace qprio::testing
