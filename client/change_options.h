// ChangeOptions: `--changed-files FILE` and `--changed-since REV`, shared by `qprio prioritize` and
// `qprio record`, and the change list they give (client/changed_files.h, client/git_changes.h).
// The list is an optimisation: nothing wrong with it fails the command, also under --strict; each
// problem is one warning line and the call goes on without those changes. Not thread-safe (one
// command's options).
#pragma once

#include <CLI/CLI.hpp>

#include <filesystem>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

namespace qprio::client {

struct ChangeOptions {
  std::string changed_files;  // a file with one path per line, or "-" for standard input
  std::string changed_since;  // a git revision; empty: none
};

void add_change_options(CLI::App& app, ChangeOptions& options);

// The files to send as `changed_files`: nullopt when neither option gave a list (no option, or every
// source failed: then qpriod is told nothing rather than "nothing changed"); else both sources
// merged, fitted to qpriod's bounds. Warnings go to `warnings`, one line each.
// `timeout_seconds`: the command's --timeout, which also bounds git (at least kMinGitTimeout);
// `checkout`: where git runs (empty: the working directory, as the commands use it).
std::optional<std::vector<std::string>> collect_changed_files(const ChangeOptions& options, double timeout_seconds,
                                                              std::ostream& warnings,
                                                              const std::filesystem::path& checkout = {});

}  // namespace qprio::client
