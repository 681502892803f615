#include "server/commands/copy_command.h"

#include <CLI/CLI.hpp>

#include <iostream>
#include <string>

#include "server/commands/command_line.h"
#include "server/store/copy.h"
#include "server/store/store.h"
#include "server/store/store_error.h"

namespace qprio::server {

int run_copy_command(int argc, char** argv) {
  CLI::App app{"qpriod copy: copy a whole qpriod database into an empty one (SQLite <-> PostgreSQL)"};
  app.name("qpriod copy");
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  std::string from;
  std::string to;
  app.add_option("--from", from, "the source: a SQLite path or a postgresql:// URI")->required();
  app.add_option("--to", to, "the destination, empty (created and migrated if needed): a path or a URI")->required();
  app.footer(
      "Every project with its cycles, results, histories, model, evaluations and served orders is read\n"
      "from one snapshot of the source and written in one transaction, so a failed copy leaves the\n"
      "destination as it was. Stop the daemons of the source first if nothing may be missing from the\n"
      "copy. Passwords may come from PGPASSWORD or ~/.pgpass. Exit status 0 done, 1 failed, 2 usage.");
  if (const auto done = parse_command_line(app, argc, argv)) return *done;
  try {
    const store::CopyReport report = store::copy_database(from, to);
    std::cout << "copied " << report.projects() << " projects and " << report.cycles() << " cycles from "
              << store::redacted_db(from) << " to " << store::redacted_db(to) << " (";
    bool first = true;
    for (const auto& [table, rows] : report.rows) {
      std::cout << (first ? "" : ", ") << table << " " << rows;
      first = false;
    }
    std::cout << ")\n";
    return 0;
  } catch (const store::StoreError& e) {
    std::cerr << "qpriod copy: failed (" << store::to_string(e.kind()) << "): " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "qpriod copy: failed: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace qprio::server
