#include "tests/support/run_command.h"

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "tests/support/text.h"

namespace qprio::testing {

std::string shell_quote(const std::string& word) {
  std::string out = "'";
  for (const char c : word) {
    if (c == '\'') out += "'\\''";
    else out += c;
  }
  return out + "'";
}


CommandRun run_command(const std::vector<std::string>& argv, const std::vector<std::string>& env,
                       const std::filesystem::path& cwd, std::chrono::seconds timeout) {
  static std::atomic<int> counter{0};
  const std::filesystem::path io = std::filesystem::temp_directory_path() /
                                   ("qprio-run-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  std::filesystem::create_directories(io);
  std::string command;
  const auto word = [&command](const std::string& w) {
    command.push_back(' ');
    command.append(w);
  };
  if (!cwd.empty()) {
    word("cd");
    word(shell_quote(cwd.string()));
    word("&&");
  }
  word("timeout -k 5");
  word(std::to_string(timeout.count()));
  // The CI's own pull/merge request base too: the plugins default their change list to it.
  word("env -u QPRIO_SERVER -u QPRIO_PROJECT -u QPRIO_CYCLE -u QPRIO_TOKEN -u QPRIO_TIME_BUDGET"
       " -u QPRIO_CHANGED_SINCE -u GITHUB_BASE_REF -u CI_MERGE_REQUEST_DIFF_BASE_SHA");
  for (const std::string& e : env) {
    if (!e.empty() && e[0] == '-') {
      word("-u");
      word(shell_quote(e.substr(1)));
    }
  }
  for (const std::string& e : env)
    if (!e.empty() && e[0] != '-') word(shell_quote(e));
  for (const std::string& a : argv) word(shell_quote(a));
  word("</dev/null >");
  command.append(shell_quote((io / "out").string()));
  word("2>");
  command.append(shell_quote((io / "err").string()));
  const int status = std::system(command.c_str());
  CommandRun run;
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (run.exit_code == 124 || run.exit_code == 137) run.exit_code = -1;
  run.out = read_text_file(io / "out");
  run.err = read_text_file(io / "err");
  std::filesystem::remove_all(io);
  return run;
}

}  // namespace qprio::testing
