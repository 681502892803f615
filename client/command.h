// Command: one `qprio` subcommand, registered on the CLI11 app and run after parsing succeeds.
// Registration happens once in main; not thread-safe.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <stdexcept>
#include <string>

namespace qprio::client {

struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;  // returns the process exit status
};

// Bad arguments found after parsing (ranges, formats): main prints "qprio: <message>", exits 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

Command add_taxi_command(CLI::App& parent);
Command add_replay_command(CLI::App& parent);
Command add_record_command(CLI::App& parent);
Command add_prioritize_command(CLI::App& parent);
Command add_flaky_command(CLI::App& parent);
Command add_subsets_command(CLI::App& parent);

}  // namespace qprio::client
