-- qprio schema version 10: the order a cycle's tests actually ran, and evaluations that score it.
-- cycles.executed_order: the POST's executed_order (a JSON array of test names, first to run first, the
-- distinct names of some of the cycle's results), as the runner reported it; NULL when the POST gave
-- none (every cycle before version 10). Read back whole by GET .../cycles/{cycle}.
ALTER TABLE cycles ADD COLUMN executed_order TEXT;
-- evaluations.source gains 'executed': the cycle was scored with the order it ran in (its executed
-- order, then the results it did not list in the served or model order). SQLite cannot alter a CHECK,
-- so the table is rebuilt (as schema 2 rebuilt results): every row copied, same columns, same checks.
CREATE TABLE evaluations_v10 (
  cycle_id  INTEGER PRIMARY KEY REFERENCES cycles(id) ON DELETE CASCADE,
  -- Metrics lie in [0, 1]; the slack absorbs floating-point rounding of a perfect order.
  apfd      REAL CHECK (apfd  IS NULL OR apfd  BETWEEN -1e-9 AND 1.000000001),
  apfdc     REAL CHECK (apfdc IS NULL OR apfdc BETWEEN -1e-9 AND 1.000000001),
  nrpa      REAL CHECK (nrpa  IS NULL OR nrpa  BETWEEN -1e-9 AND 1.000000001),
  source    TEXT NOT NULL CHECK (source = 'served' OR source = 'model' OR source = 'executed'),
  first_failure_seconds REAL CHECK (first_failure_seconds IS NULL OR first_failure_seconds >= 0),
  baseline  TEXT,
  baseline_apfd REAL CHECK (baseline_apfd IS NULL OR baseline_apfd BETWEEN -1e-9 AND 1.000000001),
  baseline_apfdc REAL CHECK (baseline_apfdc IS NULL OR baseline_apfdc BETWEEN -1e-9 AND 1.000000001),
  baseline_nrpa REAL CHECK (baseline_nrpa IS NULL OR baseline_nrpa BETWEEN -1e-9 AND 1.000000001),
  baseline_first_failure_seconds REAL
    CHECK (baseline_first_failure_seconds IS NULL OR baseline_first_failure_seconds >= 0),
  change_moved_order INTEGER
    CHECK (change_moved_order IS NULL OR change_moved_order = 0 OR change_moved_order = 1)
);
INSERT INTO evaluations_v10 (cycle_id, apfd, apfdc, nrpa, source, first_failure_seconds, baseline, baseline_apfd,
                             baseline_apfdc, baseline_nrpa, baseline_first_failure_seconds, change_moved_order)
  SELECT cycle_id, apfd, apfdc, nrpa, source, first_failure_seconds, baseline, baseline_apfd,
         baseline_apfdc, baseline_nrpa, baseline_first_failure_seconds, change_moved_order
    FROM evaluations;
DROP TABLE evaluations;
ALTER TABLE evaluations_v10 RENAME TO evaluations;
