// Interim registration so the CLI links while this command is being written.
#include "client/command.h"

#include <iostream>

namespace qprio::client {

Command add_replay_command(CLI::App& parent) {
  Command command;
  command.app = parent.add_subcommand("replay", "(being built)");
  command.run = [] {
    std::cerr << "qprio: 'replay' is not built yet\n";
    return 1;
  };
  return command;
}

}  // namespace qprio::client
