// --changed-since against real git (Debian's git 2.39) in throwaway repositories: a branch's changed
// files as `git diff --name-only REV...HEAD` names them, and the ways git fails (no repository, a
// shallow clone without REV, git missing, a REV git would take as an option), each one warning and
// no change list. Also the subprocess runner git goes through: no shell, a deadline, an output bound.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "client/change_options.h"
#include "client/git_changes.h"
#include "client/subprocess.h"
#include "tests/support/temp_dir.h"
#include "tests/support/text.h"

namespace qprio::client {
namespace {

namespace fs = std::filesystem;
using qprio::testing::TempDir;
using Files = std::vector<std::string>;

constexpr std::chrono::milliseconds kGit{30000};

// git with an identity of its own, so the machine's config (or lack of one) does not matter.
void git(const fs::path& dir, std::vector<std::string> args) {
  std::vector<std::string> argv = {"git", "-c", "user.name=qprio test", "-c", "user.email=test@qprio.invalid",
                                   "-c", "commit.gpgsign=false", "-c", "protocol.file.allow=always"};
  argv.insert(argv.end(), args.begin(), args.end());
  SubprocessLimits limits;
  limits.timeout = kGit;
  const SubprocessResult run = run_subprocess(argv, dir, limits);
  ASSERT_TRUE(run.succeeded()) << args.front() << ": " << run.spawn_error << run.err;
}

void write(const fs::path& file, const std::string& text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file) << text;
}

// main: base commit; feature (checked out): three commits changing four files, one with a blank in its name.
void make_repository(const fs::path& dir) {
  git(dir, {"init", "-q", "-b", "main"});
  write(dir / "src/cart.cc", "1\n");
  write(dir / "src/price.cc", "1\n");
  write(dir / "tests/test_cart.py", "1\n");
  write(dir / "README", "1\n");
  git(dir, {"add", "-A"});
  git(dir, {"commit", "-q", "-m", "base"});
  git(dir, {"checkout", "-q", "-b", "feature"});
  write(dir / "src/cart.cc", "2\n");
  git(dir, {"commit", "-q", "-am", "cart"});
  write(dir / "tests/test_cart.py", "2\n");
  write(dir / "docs/new page.md", "new\n");
  git(dir, {"add", "-A"});
  git(dir, {"commit", "-q", "-m", "tests and docs"});
  git(dir, {"rm", "-q", "README"});
  git(dir, {"commit", "-q", "-m", "no readme"});
}

// main moves on after the branch point: those files are not the branch's change (the three dots).
void advance_main(const fs::path& dir) {
  git(dir, {"checkout", "-q", "main"});
  write(dir / "src/price.cc", "main moved\n");
  git(dir, {"commit", "-q", "-am", "main moved"});
  git(dir, {"checkout", "-q", "feature"});
}

const Files kFeatureChange = {"README", "docs/new page.md", "src/cart.cc", "tests/test_cart.py"};

TEST(GitChangedSince, NamesTheFilesTheBranchChangedSinceItsMergeBase) {
  TempDir repo;
  make_repository(repo.path());
  advance_main(repo.path());
  const GitChanges changes = git_changed_since("main", repo.path(), kGit);
  EXPECT_EQ(changes.problem, "");
  EXPECT_EQ(changes.files, kFeatureChange);  // not src/price.cc, which only main changed
}

TEST(GitChangedSince, PathsAreRepositoryRelativeFromASubdirectoryToo) {
  TempDir repo;
  make_repository(repo.path());
  const GitChanges changes = git_changed_since("main", repo.path() / "src", kGit);
  EXPECT_EQ(changes.problem, "");
  EXPECT_EQ(changes.files, kFeatureChange);
}

TEST(GitChangedSince, NoChangeIsAnEmptyListNotAProblem) {
  TempDir repo;
  make_repository(repo.path());
  const GitChanges changes = git_changed_since("HEAD", repo.path(), kGit);
  EXPECT_EQ(changes.problem, "");
  EXPECT_TRUE(changes.files.empty());
}

TEST(GitChangedSince, ADirectoryOutsideAnyRepositoryIsAProblemNamingGitsComplaint) {
  TempDir plain;
  const GitChanges changes = git_changed_since("main", plain.path(), kGit);
  EXPECT_TRUE(changes.files.empty());
  EXPECT_NE(changes.problem.find("git diff --name-only main...HEAD"), std::string::npos) << changes.problem;
  // git 2.39 says "warning: Not a git repository. Use --no-index ..." (exit 129).
  EXPECT_NE(changes.problem.find("ot a git repository"), std::string::npos) << changes.problem;
  EXPECT_EQ(changes.problem.find('\n'), std::string::npos) << "one line";
}

TEST(GitChangedSince, AnUnknownRevisionIsAProblem) {
  TempDir repo;
  make_repository(repo.path());
  const GitChanges changes = git_changed_since("origin/no-such-branch", repo.path(), kGit);
  EXPECT_TRUE(changes.files.empty());
  EXPECT_NE(changes.problem.find("origin/no-such-branch"), std::string::npos) << changes.problem;
}

TEST(GitChangedSince, ARevisionLookingLikeAnOptionNeverReachesGit) {
  TempDir repo;
  make_repository(repo.path());
  const fs::path target = repo.path() / "written";
  const GitChanges changes = git_changed_since("--output=" + target.string(), repo.path(), kGit);
  EXPECT_TRUE(changes.files.empty());
  EXPECT_NE(changes.problem.find("is not a revision"), std::string::npos) << changes.problem;
  EXPECT_FALSE(fs::exists(target));
}

TEST(GitChangedSince, GitMissingIsAProblemNotACrash) {
  TempDir repo;
  const char* saved = ::getenv("PATH");
  const std::string path = saved ? saved : "";
  ::setenv("PATH", repo.path().c_str(), 1);  // an empty directory: no git on this PATH
  const GitChanges changes = git_changed_since("main", repo.path(), kGit);
  ::setenv("PATH", path.c_str(), 1);
  EXPECT_TRUE(changes.files.empty());
  EXPECT_NE(changes.problem.find("cannot run git"), std::string::npos) << changes.problem;
}

TEST(CollectChangedFiles, AShallowCloneWithoutTheBaseGivesOneWarningAndNoChangeList) {
  TempDir origin, work;
  make_repository(origin.path());
  // What actions/checkout does by default: one commit of one branch.
  git(work.path(), {"clone", "-q", "--depth", "1", "--branch", "feature",
                    "file://" + origin.path().string(), "clone"});
  const fs::path clone = work.path() / "clone";
  ChangeOptions options;
  options.changed_since = "origin/main";
  std::ostringstream warnings;
  const auto files = collect_changed_files(options, 5.0, warnings, clone);
  EXPECT_FALSE(files.has_value()) << "qpriod is told nothing rather than \"nothing changed\"";
  EXPECT_EQ(qprio::testing::count_lines_with(warnings.str(), "qprio: warning:"), 1u) << warnings.str();
  const std::string said = warnings.str();
  EXPECT_EQ(std::count(said.begin(), said.end(), '\n'), 1) << "one line";
  EXPECT_NE(warnings.str().find("shallow clone"), std::string::npos) << warnings.str();
  EXPECT_NE(warnings.str().find("going on without changed files"), std::string::npos) << warnings.str();

  // Fetching the base with enough history (docs/CI.md) makes the same call work.
  git(clone, {"fetch", "-q", "--unshallow", "origin", "main:refs/remotes/origin/main"});
  std::ostringstream none;
  const auto fetched = collect_changed_files(options, 5.0, none, clone);
  EXPECT_EQ(none.str(), "");
  ASSERT_TRUE(fetched.has_value());
  EXPECT_EQ(*fetched, kFeatureChange);
}

TEST(CollectChangedFiles, AFileAndGitAreMergedWithoutRepeats) {
  TempDir repo;
  make_repository(repo.path());
  write(repo.path() / "list.txt", "src/extra.cc\r\nsrc/cart.cc\r\n\r\n");
  ChangeOptions options;
  options.changed_files = (repo.path() / "list.txt").string();
  options.changed_since = "main";
  std::ostringstream warnings;
  const auto files = collect_changed_files(options, 5.0, warnings, repo.path());
  EXPECT_EQ(warnings.str(), "");
  ASSERT_TRUE(files.has_value());
  EXPECT_EQ(*files, (Files{"src/extra.cc", "src/cart.cc", "README", "docs/new page.md", "tests/test_cart.py"}));
}

TEST(CollectChangedFiles, AnUnreadableListIsOneWarningAndNoOptionIsNoList) {
  ChangeOptions options;
  std::ostringstream quiet;
  EXPECT_FALSE(collect_changed_files(options, 5.0, quiet).has_value());
  EXPECT_EQ(quiet.str(), "");
  options.changed_files = "/nonexistent/changed.txt";
  std::ostringstream warnings;
  EXPECT_FALSE(collect_changed_files(options, 5.0, warnings).has_value());
  EXPECT_EQ(qprio::testing::count_lines_with(warnings.str(), "qprio: warning: --changed-files: cannot read"), 1u)
      << warnings.str();
}

TEST(GitTopLevel, IsTheCheckoutsRootFromAnySubdirectoryAndNothingOutside) {
  TempDir repo, plain;
  make_repository(repo.path());
  const auto top = git_top_level(repo.path() / "src", kGit);
  ASSERT_TRUE(top.has_value());
  EXPECT_EQ(fs::canonical(*top), fs::canonical(repo.path()));
  EXPECT_FALSE(git_top_level(plain.path(), kGit).has_value());
}

TEST(GitTimeout, IsTheCommandsTimeoutButNeverBelowTenSeconds) {
  EXPECT_EQ(git_timeout(5.0), std::chrono::milliseconds(10000));
  EXPECT_EQ(git_timeout(42.5), std::chrono::milliseconds(42500));
  EXPECT_EQ(git_timeout(-1.0), std::chrono::milliseconds(10000));
}

TEST(Subprocess, ArgumentsReachTheProgramUnexpanded) {
  const SubprocessResult run = run_subprocess({"printf", "%s|%s", "a b*", "$HOME;`id`"}, {}, {});
  ASSERT_TRUE(run.succeeded()) << run.spawn_error << run.err;
  EXPECT_EQ(run.out, "a b*|$HOME;`id`");
}

TEST(Subprocess, AProgramPastItsDeadlineIsKilled) {
  SubprocessLimits limits;
  limits.timeout = std::chrono::milliseconds(200);
  const auto start = std::chrono::steady_clock::now();
  const SubprocessResult run = run_subprocess({"sleep", "30"}, {}, limits);
  EXPECT_TRUE(run.timed_out);
  EXPECT_FALSE(run.succeeded());
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
}

TEST(Subprocess, OutputBeyondTheBoundStopsTheProgram) {
  SubprocessLimits limits;
  limits.max_stdout_bytes = 1000;
  const SubprocessResult run = run_subprocess({"yes"}, {}, limits);
  EXPECT_TRUE(run.output_truncated);
  EXPECT_EQ(run.out.size(), 1000u);
}

TEST(Subprocess, ExitStatusAndStderrAreReported) {
  const SubprocessResult run = run_subprocess({"sh", "-c", "echo oops >&2; exit 3"}, {}, {});
  EXPECT_EQ(run.exit_code, 3);
  EXPECT_EQ(run.err, "oops\n");
  EXPECT_FALSE(run.succeeded());
}

}  // namespace
}  // namespace qprio::client
