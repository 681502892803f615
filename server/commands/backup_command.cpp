#include "server/commands/backup_command.h"

#include <CLI/CLI.hpp>

#include <iostream>
#include <string>

#include "server/commands/command_line.h"
#include "server/store/sqlite/backup.h"
#include "server/store/store.h"
#include "server/store/store_error.h"

namespace qprio::server {

namespace {

void print_check(const std::string& file, const store::DatabaseCheck& check) {
  std::cout << file << ": integrity ok, schema version " << check.schema_version;
  if (check.schema_version < check.latest_schema_version) {
    std::cout << " (qpriod migrates it to " << check.latest_schema_version << " when it opens it)";
  }
  std::cout << ", " << check.projects << " projects, " << check.cycles << " cycles, " << check.bytes << " bytes\n";
}

}  // namespace

int run_backup_command(int argc, char** argv) {
  CLI::App app{"qpriod backup: a consistent copy of qpriod's database, safe while the daemon runs"};
  app.name("qpriod backup");
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  std::string db;
  std::string to;
  std::string check;
  app.add_option("--db", db, "the database to copy")->envname("QPRIO_DB");
  auto* to_option = app.add_option("--to", to, "the backup file to write (replaced only by a verified copy)");
  auto* check_option = app.add_option("--check", check, "check a backup before restoring it, write nothing");
  to_option->excludes(check_option);
  app.footer(
      "The copy is taken with SQLite's online backup API from one snapshot, then checked (PRAGMA\n"
      "integrity_check, foreign keys, qprio's application id and schema version) before it is renamed\n"
      "over FILE. Restore: stop qpriod, copy the checked file to its --db path (remove a stale -wal and\n"
      "-shm beside it), start qpriod. Exit status 0 done, 1 failed, 2 usage.");
  if (const auto done = parse_command_line(app, argc, argv)) return *done;
  if (check.empty() && to.empty()) {
    std::cerr << "qpriod backup: give --to FILE (with --db PATH) or --check FILE\n";
    return 2;
  }
  try {
    if (!check.empty()) {
      print_check(check, store::check_database(check));
      return 0;
    }
    if (db.empty()) {
      std::cerr << "qpriod backup: --db PATH (or QPRIO_DB) names the database to copy\n";
      return 2;
    }
    if (store::is_postgres_uri(db)) {
      std::cerr << "qpriod backup: backs up SQLite files; back up PostgreSQL with pg_dump or WAL archiving "
                   "(docs/deploy.md), or take a SQLite copy with qpriod copy --from URI --to FILE\n";
      return 2;
    }
    const store::DatabaseCheck result = store::backup_database(db, to);
    std::cout << "backup of " << db << " written to ";
    print_check(to, result);
    return 0;
  } catch (const store::StoreError& e) {
    std::cerr << "qpriod backup: " << (check.empty() ? "failed" : "check failed") << " ("
              << store::to_string(e.kind()) << "): " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "qpriod backup: failed: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace qprio::server
