// `qpriod backup`: the command line over server/store/sqlite/backup.h — take a checked online backup of a
// database (`--db PATH --to FILE`, safe while the daemon runs) or check a backup before restoring
// it (`--check FILE`). Runs in its own process, before and without any daemon part.
#pragma once

namespace qprio::server {

// argv[0] is "backup". Returns the exit status: 0 done, 1 the backup or the check failed, 2 usage.
int run_backup_command(int argc, char** argv);

}  // namespace qprio::server
