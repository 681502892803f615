#include "tests/support/cli_run.h"

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "tests/support/paths.h"
#include "tests/support/text.h"

namespace qprio::testing {

namespace {

void append_quoted(std::string& out, const std::string& word) {
  out.push_back(' ');
  out.push_back('\'');
  for (const char c : word) {
    if (c == '\'') {
      out.append("'\\''");
    } else {
      out.push_back(c);
    }
  }
  out.push_back('\'');
}


}  // namespace

CliRun run_qprio(const std::vector<std::string>& args, const std::string& stdin_text,
                 const std::vector<std::string>& env, const std::filesystem::path& cwd) {
  static std::atomic<int> counter{0};
  const std::filesystem::path io = std::filesystem::temp_directory_path() /
                                   ("qprio-cli-run-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  std::filesystem::create_directories(io);
  std::ofstream(io / "in") << stdin_text;
  std::string command;
  if (!cwd.empty()) {
    command.append("cd");
    append_quoted(command, cwd.string());
    command.append(" &&");
  }
  command.append(" env -u QPRIO_SERVER -u QPRIO_PROJECT -u QPRIO_TOKEN -u QPRIO_CHANGED_SINCE -u QPRIO_TIME_BUDGET"
                 " -u QPRIO_CONFIDENCE -u QPRIO_FULL_EVERY -u QPRIO_FULL");
  for (const std::string& e : env) append_quoted(command, e);
  append_quoted(command, qprio_binary().string());
  for (const std::string& a : args) append_quoted(command, a);
  command.append(" <");
  append_quoted(command, (io / "in").string());
  command.append(" >");
  append_quoted(command, (io / "out").string());
  command.append(" 2>");
  append_quoted(command, (io / "err").string());
  const int status = std::system(command.c_str());
  CliRun run;
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  run.out = read_text_file(io / "out");
  run.err = read_text_file(io / "err");
  std::filesystem::remove_all(io);
  return run;
}

}  // namespace qprio::testing
