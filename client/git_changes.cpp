#include "client/git_changes.h"

#include <algorithm>
#include <cmath>

#include "client/subprocess.h"

namespace qprio::client {

namespace {

// git's first line of complaint ("fatal: ambiguous argument 'main...HEAD': unknown revision ..."),
// so the one warning line says what git said.
std::string first_line(const std::string& text) {
  std::string line = text.substr(0, text.find('\n'));
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
  if (line.size() > 300) line = line.substr(0, 300) + "...";
  return line;
}

// Named, not {timeout}: aggregate initialisation with fields left out warns under -Wextra.
SubprocessLimits within(std::chrono::milliseconds timeout) {
  SubprocessLimits limits;
  limits.timeout = timeout;
  return limits;
}

std::string describe_failure(const SubprocessResult& run, std::chrono::milliseconds timeout) {
  if (!run.spawn_error.empty()) return "cannot run " + run.spawn_error;
  if (run.timed_out)
    return "git did not finish within " + std::to_string(timeout.count() / 1000) + " s";
  if (run.output_truncated) return "git printed more changed files than qprio reads";
  std::string why = "git exited with status " + std::to_string(run.exit_code);
  if (const std::string said = first_line(run.err); !said.empty()) why += ": " + said;
  return why;
}

bool is_shallow(const std::filesystem::path& dir, std::chrono::milliseconds timeout) {
  const SubprocessResult run = run_subprocess({"git", "rev-parse", "--is-shallow-repository"}, dir, within(timeout));
  return run.succeeded() && run.out.starts_with("true");
}

}  // namespace

std::chrono::milliseconds git_timeout(double timeout_seconds) noexcept {
  if (!(timeout_seconds > 0) || !std::isfinite(timeout_seconds) || timeout_seconds > 3600) return kMinGitTimeout;
  return std::max(kMinGitTimeout, std::chrono::milliseconds(static_cast<long long>(timeout_seconds * 1000)));
}

GitChanges git_changed_since(const std::string& rev, const std::filesystem::path& dir,
                             std::chrono::milliseconds timeout) {
  GitChanges changes;
  const std::string command = "git diff --name-only " + rev + "...HEAD";
  if (rev.empty() || rev.front() == '-') {
    changes.problem = "--changed-since '" + rev + "' is not a revision";
    return changes;
  }
  // -z: paths raw and NUL-separated (no quoting of unusual names); diff.relative=false: paths from the
  // top level even under a user's config (older gits ignore the unknown key, unlike --no-relative).
  const SubprocessResult run = run_subprocess(
      {"git", "-c", "diff.relative=false", "diff", "--name-only", "-z", "--no-color", rev + "...HEAD", "--"}, dir,
      within(timeout));
  if (!run.succeeded()) {
    changes.problem = command + ": " + describe_failure(run, timeout);
    if (run.spawn_error.empty() && !run.timed_out && run.exit_code != 0 && is_shallow(dir, timeout))
      changes.problem += " (a shallow clone: fetch " + rev + " and the history down to the merge base, see docs/CI.md)";
    return changes;
  }
  std::size_t start = 0;
  while (start < run.out.size()) {
    std::size_t end = run.out.find('\0', start);
    if (end == std::string::npos) end = run.out.size();
    if (end > start) changes.files.emplace_back(run.out, start, end - start);
    start = end + 1;
  }
  return changes;
}

std::optional<std::string> git_commit_message(const std::filesystem::path& dir, std::chrono::milliseconds timeout) {
  SubprocessLimits limits = within(timeout);
  limits.max_stdout_bytes = 1u << 20;  // a commit message; a longer one is not read at all
  const SubprocessResult run = run_subprocess({"git", "log", "-1", "--format=%B"}, dir, limits);
  if (!run.succeeded()) return std::nullopt;
  return run.out;
}

std::optional<std::filesystem::path> git_top_level(const std::filesystem::path& dir, std::chrono::milliseconds timeout) {
  const SubprocessResult run = run_subprocess({"git", "rev-parse", "--show-toplevel"}, dir, within(timeout));
  if (!run.succeeded()) return std::nullopt;
  std::string top = run.out;
  while (!top.empty() && (top.back() == '\n' || top.back() == '\r')) top.pop_back();
  if (top.empty()) return std::nullopt;
  return std::filesystem::path(top);
}

}  // namespace qprio::client
