// Subprocess: runs one program with an argument vector (posix_spawnp: no shell, so nothing in an
// argument is ever expanded or split), stdin from /dev/null, and captures its stdout and stderr, within
// a deadline and an output bound. For the git calls of the changed-file options; not a general job runner.
// Never throws: whatever keeps the program from running comes back as spawn_error.
// Blocking; safe from any thread (each call owns its pipes and child).
#pragma once

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace qprio::client {

struct SubprocessLimits {
  std::chrono::milliseconds timeout{10000};     // then the child is killed (SIGKILL) and reaped
  std::size_t max_stdout_bytes = 64u << 20;     // then too: a runaway output is not buffered without bound
};

struct SubprocessResult {
  // Set when the program could not run at all (not found, not executable), e.g. "git: No such file or directory".
  std::string spawn_error;
  bool timed_out = false;
  bool output_truncated = false;  // stopped at max_stdout_bytes
  int exit_code = -1;             // the exit status; -1 when it was killed or died of a signal
  std::string out;
  std::string err;                // at most 64 KiB kept (for messages)

  bool succeeded() const noexcept {
    return spawn_error.empty() && !timed_out && !output_truncated && exit_code == 0;
  }
};

// `argv[0]` is looked up in PATH. `cwd` empty: this process's working directory.
SubprocessResult run_subprocess(const std::vector<std::string>& argv, const std::filesystem::path& cwd,
                                const SubprocessLimits& limits);

}  // namespace qprio::client
