-- qprio schema version 2: results no longer reference tests through a foreign key, and lose the
-- results_by_test index that only that key's cascade needed.
-- Why: every cycle adds one (test_id, cycle_id) entry per test, spread over the whole index, so each
-- commit dirtied (and fsynced through the WAL) nearly every leaf page of it; the cost of a commit grew
-- with the project's history (a 1,000-test project after 200 cycles: ~100 ms instead of ~7 ms).
-- Integrity is kept without it: tests are only ever deleted together with their project, whose
-- cycles cascade to these rows; results are read by cycle only.
CREATE TABLE results_v2 (
  cycle_id  INTEGER NOT NULL REFERENCES cycles(id) ON DELETE CASCADE,
  test_id   INTEGER NOT NULL,  -- tests(id) of the cycle's project (see above)
  verdict   TEXT    NOT NULL
            CHECK (verdict = 'passed' OR verdict = 'failed' OR verdict = 'error' OR verdict = 'skipped'),
  duration  REAL    NOT NULL CHECK (duration >= 0),
  flaky     INTEGER NOT NULL CHECK (flaky = 0 OR flaky = 1),
  runs      INTEGER NOT NULL CHECK (runs >= 1),
  PRIMARY KEY (cycle_id, test_id)
) WITHOUT ROWID;
INSERT INTO results_v2 (cycle_id, test_id, verdict, duration, flaky, runs)
  SELECT cycle_id, test_id, verdict, duration, flaky, runs FROM results;
DROP TABLE results;
ALTER TABLE results_v2 RENAME TO results;
