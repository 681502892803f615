// Throwaway git checkouts for the tests of the changed-file options (qprio --changed-since, the
// pytest plugin's and the Jest sequencer's): git with an identity of its own, so neither the
// machine's config nor its absence matters. Header-only over run_command; safe from any thread.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "tests/support/run_command.h"

namespace qprio::testing {

// Runs git in `dir`; a failure fails the calling test (ASSERT inside: check HasFatalFailure()).
inline void git(const std::filesystem::path& dir, const std::vector<std::string>& args) {
  std::vector<std::string> argv = {"git", "-c", "user.name=qprio test", "-c", "user.email=test@qprio.invalid",
                                   "-c", "commit.gpgsign=false"};
  argv.insert(argv.end(), args.begin(), args.end());
  const CommandRun run = run_command(argv, {}, dir, std::chrono::seconds(60));
  ASSERT_EQ(run.exit_code, 0) << "git " << args.front() << ": " << run.out << run.err;
}

// `dir` as a repository whose branch `main` holds everything in it now, with `branch` checked out.
inline void commit_all_as_main(const std::filesystem::path& dir, const std::string& branch = "feature") {
  git(dir, {"init", "-q", "-b", "main"});
  git(dir, {"add", "-A"});
  git(dir, {"commit", "-q", "-m", "base"});
  git(dir, {"checkout", "-q", "-b", branch});
}

// Writes `text` to `dir/relative` and commits it on the current branch.
inline void commit_file(const std::filesystem::path& dir, const std::string& relative, const std::string& text) {
  std::filesystem::create_directories((dir / relative).parent_path());
  std::ofstream(dir / relative) << text;
  git(dir, {"add", "-A"});
  git(dir, {"commit", "-q", "-m", "change " + relative});
}

}  // namespace qprio::testing
