// Reading a qpriod subcommand's command line, one way for every subcommand (`copy`, `backup`): --help
// prints the help and exits 0, a usage error prints "qpriod NAME: what" and exits 2. Stateless.
#pragma once

#include <CLI/CLI.hpp>

#include <optional>

namespace qprio::server {

// Parses argv into `app`. Returns the exit status when the command is done (help: 0, usage error: 2,
// each printed), nothing when the command should go on.
std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv);

}  // namespace qprio::server
