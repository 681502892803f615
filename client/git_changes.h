// GitChanges: what a git checkout says about the change a CI cycle tests, for --changed-since:
// the files changed between the merge base of REV and HEAD (`git diff --name-only REV...HEAD`), the
// commit message of HEAD (for "[qprio full]"), and the checkout's top level (to make a runner's
// absolute file paths repository-relative). git runs without a shell (client/subprocess.h). A change
// list is an optimisation, so nothing here throws for git's sake: a problem comes back as one line for
// the caller's one warning.
// Blocking; safe from any thread.
#pragma once

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace qprio::client {

// How long one git call may take: a merge base in a large repository on a cold disk takes seconds,
// more than a request to qpriod should, so the caller's --timeout counts but never below this.
constexpr std::chrono::milliseconds kMinGitTimeout{10000};
std::chrono::milliseconds git_timeout(double timeout_seconds) noexcept;

struct GitChanges {
  std::vector<std::string> files;  // repository-relative paths exactly as git names them, in git's order
  // Empty when git answered; else why there is no change list, one line without the "qprio: warning: ".
  std::string problem;
};

// `git diff --name-only -z REV...HEAD --` in `dir` (empty: the working directory). A REV that git could
// take as an option (starting with '-') is refused without running git.
GitChanges git_changed_since(const std::string& rev, const std::filesystem::path& dir,
                             std::chrono::milliseconds timeout);

// `git log -1 --format=%B` in `dir`: the commit message of HEAD, for the "[qprio full]" escape hatch;
// nullopt when git fails (not a checkout, git missing, past the deadline): then there is no full run.
std::optional<std::string> git_commit_message(const std::filesystem::path& dir, std::chrono::milliseconds timeout);

// `git rev-parse --show-toplevel` in `dir`; nullopt when `dir` is not in a work tree (or git fails).
std::optional<std::filesystem::path> git_top_level(const std::filesystem::path& dir, std::chrono::milliseconds timeout);

}  // namespace qprio::client
