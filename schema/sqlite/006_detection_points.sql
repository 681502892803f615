-- qprio schema version 6: what the dashboard's detection curve and first-failure chart need per
-- evaluated cycle and no score keeps: the cycle's total test time and, for qprio's evaluated order, the
-- shadow baseline's and the optimal order (failing tests first, shortest first), the share of the
-- cycle's test time spent when each failure was found (ascending, up to and including the failing
-- test; a JSON array of numbers in [0, 1]). Written with the evaluation in the cycle's transaction;
-- cycles recorded before version 6 have no row.
CREATE TABLE cycle_detections (
  cycle_id      INTEGER PRIMARY KEY REFERENCES cycles(id) ON DELETE CASCADE,
  cycle_seconds REAL NOT NULL CHECK (cycle_seconds >= 0),
  qprio         TEXT NOT NULL,
  baseline      TEXT NOT NULL,
  optimal       TEXT NOT NULL
);
