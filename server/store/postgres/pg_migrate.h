// PostgreSQL schema migration: brings a database to the newest schema/postgres/NNN_*.sql, its version
// kept in the qprio_schema table, under a session advisory lock so replicas starting together migrate
// once (the others wait, then find nothing left to do).
// Not thread-safe: runs on one connection, before the store lends out any other.
#pragma once

#include <span>

#include "schema/migrations.h"
#include "server/store/postgres/pg_connection.h"

namespace qprio::store::pg {

// The advisory lock key of migrations (bigint key space; project locks use the two-int4 one, so they
// never collide). 'qprimigr' in ASCII.
inline constexpr long long kMigrationLockKey = 0x717072696d696772LL;

// Applies every migration newer than the database's version, in order, each in its own transaction
// together with its version bump. Returns the version the database is at afterwards. Throws StoreError:
// schema_too_new when the database is newer than `migrations` (nothing is touched), not_a_database when
// its schema holds tables of another application.
int migrate_postgres(PgConnection& connection, std::span<const schema::Migration> migrations);
int migrate_postgres(PgConnection& connection);
int latest_postgres_schema_version();

}  // namespace qprio::store::pg
