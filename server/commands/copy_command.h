// `qpriod copy --from SRC --to DST`: the command line over server/store/copy.h — copies a whole qpriod
// database into an empty one, either side a SQLite path or a PostgreSQL URI (e.g. moving an existing
// SQLite database to PostgreSQL). Runs in its own process, without any daemon part.
#pragma once

namespace qprio::server {

// argv[0] is "copy". Returns the exit status: 0 done, 1 the copy failed, 2 usage.
int run_copy_command(int argc, char** argv);

}  // namespace qprio::server
