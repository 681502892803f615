#include <csignal>
#include <cstdio>
#include <exception>
#include <iostream>
#include <vector>

#include "client/command.h"

int main(int argc, char** argv) {
  using namespace qprio::client;
  // httplib writes without MSG_NOSIGNAL: a server that closes early (413) must be an error we report, not a
  // SIGPIPE that kills the CI step without a word.
  std::signal(SIGPIPE, SIG_IGN);
  CLI::App app{"qprio: test prioritization for CI, and the Taxi-v3 Q-learning benchmark"};
  app.set_version_flag("--version", std::string("qprio ") + QPRIO_VERSION);
  app.require_subcommand(1, 1);
  std::vector<Command> commands = {add_taxi_command(app), add_replay_command(app),
                                   add_record_command(app), add_prioritize_command(app),
                                   add_flaky_command(app), add_subsets_command(app)};
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // One line, and status 2 for every usage error, whatever CLI11's own code is.
    std::cerr << "qprio: " << e.what() << "\n";
    return 2;
  }
  for (const Command& command : commands) {
    if (!command.app->parsed()) continue;
    try {
      return command.run();
    } catch (const UsageError& e) {
      std::cerr << "qprio: " << e.what() << "\n";
      return 2;
    } catch (const std::exception& e) {
      std::cerr << "qprio: " << e.what() << "\n";
      return 1;
    }
  }
  return 2;
}
