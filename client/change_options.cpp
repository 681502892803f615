#include "client/change_options.h"

#include <fstream>
#include <iostream>

#include "client/changed_files.h"
#include "client/git_changes.h"

namespace qprio::client {

void add_change_options(CLI::App& app, ChangeOptions& options) {
  app.add_option("--changed-files", options.changed_files,
                 "File listing the repository-relative paths this change touched, one per line (- for stdin); sent "
                 "as changed_files. Problems with it are a warning, never a failure, also under --strict")
      ->type_name("FILE");
  app.add_option("--changed-since", options.changed_since,
                 "Send the files of `git diff --name-only REV...HEAD` (run here, in the checkout) as changed_files, "
                 "e.g. origin/main. When git fails (no repository, a shallow clone without REV, git missing) one "
                 "warning and the call goes on without changes, also under --strict: the list is an optimisation")
      ->type_name("REV")
      ->envname("QPRIO_CHANGED_SINCE");
}

std::optional<std::vector<std::string>> collect_changed_files(const ChangeOptions& options, double timeout_seconds,
                                                              std::ostream& warnings,
                                                              const std::filesystem::path& checkout) {
  std::optional<std::vector<std::string>> files;
  const auto take = [&](std::vector<std::string> more) {
    if (!files) files.emplace();
    files->insert(files->end(), std::make_move_iterator(more.begin()), std::make_move_iterator(more.end()));
  };
  if (!options.changed_files.empty()) {
    if (options.changed_files == "-") {
      take(read_changed_files(std::cin));
    } else if (std::ifstream in(options.changed_files); in) {
      take(read_changed_files(in));
    } else {
      warnings << "qprio: warning: --changed-files: cannot read " << options.changed_files
               << "; going on without its changed files\n";
    }
  }
  if (!options.changed_since.empty()) {
    GitChanges changes = git_changed_since(options.changed_since, checkout, git_timeout(timeout_seconds));
    if (changes.problem.empty())
      take(std::move(changes.files));
    else
      warnings << "qprio: warning: " << changes.problem << "; going on without changed files from git\n";
  }
  if (files) {
    const bool had_files = !files->empty();
    if (const std::string why = fit_changed_files(*files); !why.empty()) warnings << "qprio: warning: " << why << "\n";
    // Everything dropped is not "nothing changed".
    if (had_files && files->empty()) files.reset();
  }
  return files;
}

}  // namespace qprio::client
