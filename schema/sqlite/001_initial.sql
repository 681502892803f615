-- qprio schema version 1: projects, their tests, cycles with results, rolling per-test features,
-- the learned model, orders served by prioritize, and per-cycle evaluation.
-- Applied by server/store/sqlite/sqlite_migrate.cpp inside one transaction that also sets PRAGMA user_version.
-- Every child row cascades from its project so DELETE FROM projects removes a project entirely.
-- Times are Unix milliseconds (UTC) written by the store.
-- Enumerations are checked with OR chains, not IN (...): SQLite builds an ephemeral table for an IN
-- list on every row written, which dominated the cost of committing a cycle.

-- 'qpri' in ASCII: lets the store recognise a database that belongs to another application.
PRAGMA application_id = 1903194729;

CREATE TABLE projects (
  id          INTEGER PRIMARY KEY,
  name        TEXT    NOT NULL UNIQUE,
  created_at  INTEGER NOT NULL
);

CREATE TABLE tests (
  id             INTEGER PRIMARY KEY,
  project_id     INTEGER NOT NULL REFERENCES projects(id) ON DELETE CASCADE,
  name           TEXT    NOT NULL,
  first_seen_seq INTEGER NOT NULL,
  -- Sequence number of the latest cycle with a result for this test: "tests of the recent cycles"
  -- is a scan of the project's tests instead of its results. Deliberately not indexed: the index
  -- would be rewritten for every test of every cycle, and cost more per commit than the scan costs
  -- per prioritize.
  last_seen_seq  INTEGER NOT NULL,
  UNIQUE (project_id, name)
);

CREATE TABLE cycles (
  id            INTEGER PRIMARY KEY,
  project_id    INTEGER NOT NULL REFERENCES projects(id) ON DELETE CASCADE,
  client_id     TEXT    NOT NULL,          -- the "cycle" string the CI job posted
  seq           INTEGER NOT NULL CHECK (seq >= 1),
  content_hash  TEXT    NOT NULL,          -- hash of the posted request: same id + same hash = retry
  tests         INTEGER NOT NULL CHECK (tests >= 0),
  failures      INTEGER NOT NULL CHECK (failures >= 0 AND failures <= tests),
  model_version INTEGER NOT NULL CHECK (model_version >= 0),  -- the version trained on this cycle
  created_at    INTEGER NOT NULL,
  UNIQUE (project_id, client_id),
  UNIQUE (project_id, seq)
);

CREATE TABLE results (
  cycle_id  INTEGER NOT NULL REFERENCES cycles(id) ON DELETE CASCADE,
  test_id   INTEGER NOT NULL REFERENCES tests(id) ON DELETE CASCADE,
  verdict   TEXT    NOT NULL
            CHECK (verdict = 'passed' OR verdict = 'failed' OR verdict = 'error' OR verdict = 'skipped'),
  duration  REAL    NOT NULL CHECK (duration >= 0),
  flaky     INTEGER NOT NULL CHECK (flaky = 0 OR flaky = 1),
  runs      INTEGER NOT NULL CHECK (runs >= 1),
  PRIMARY KEY (cycle_id, test_id)
) WITHOUT ROWID;
-- Cascading deletes of tests look results up by test.
CREATE INDEX results_by_test ON results (test_id);

CREATE TABLE test_features (
  test_id           INTEGER PRIMARY KEY REFERENCES tests(id) ON DELETE CASCADE,
  history           BLOB    NOT NULL,     -- serialized qprio::tcp::TestHistory
  runs              INTEGER NOT NULL CHECK (runs >= 0),
  last_verdict      TEXT    CHECK (last_verdict IS NULL OR last_verdict = 'passed' OR last_verdict = 'failed' OR
                                   last_verdict = 'error' OR last_verdict = 'skipped'),
  last_seen_seq     INTEGER NOT NULL,
  expected_duration REAL    NOT NULL CHECK (expected_duration >= 0),
  updated_at        INTEGER NOT NULL
);

CREATE TABLE models (
  project_id      INTEGER PRIMARY KEY REFERENCES projects(id) ON DELETE CASCADE,
  version         INTEGER NOT NULL CHECK (version >= 0),
  q_table         BLOB    NOT NULL,       -- serialized qprio::tcp::Model
  hyperparameters TEXT    NOT NULL,       -- JSON object, for inspection
  cycles_seen     INTEGER NOT NULL CHECK (cycles_seen >= 0),
  updated_at      INTEGER NOT NULL
);

CREATE TABLE served_orders (
  project_id    INTEGER NOT NULL REFERENCES projects(id) ON DELETE CASCADE,
  client_id     TEXT    NOT NULL,         -- the cycle id named by the prioritize call
  test_order    TEXT    NOT NULL,         -- JSON array of test names, first to run first
  model_version INTEGER NOT NULL CHECK (model_version >= 0),
  created_at    INTEGER NOT NULL,
  PRIMARY KEY (project_id, client_id)
) WITHOUT ROWID;

CREATE TABLE evaluations (
  cycle_id  INTEGER PRIMARY KEY REFERENCES cycles(id) ON DELETE CASCADE,
  -- Metrics lie in [0, 1]; the slack absorbs floating-point rounding of a perfect order.
  apfd      REAL CHECK (apfd  IS NULL OR apfd  BETWEEN -1e-9 AND 1.000000001),
  apfdc     REAL CHECK (apfdc IS NULL OR apfdc BETWEEN -1e-9 AND 1.000000001),
  nrpa      REAL CHECK (nrpa  IS NULL OR nrpa  BETWEEN -1e-9 AND 1.000000001),
  source    TEXT NOT NULL CHECK (source = 'served' OR source = 'model')
);
