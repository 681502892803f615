-- qprio schema version 11: whether an evaluated cycle ran everything it was asked about.
-- cycle_detections.ran_everything: 1 when the cycle had no served order (posted without prioritize) or
-- every test of the served order (every requested test, selected first) is among its results (skipped
-- results count); 0 when a subset left some out. Only cycles that ran everything show where the first
-- failure falls in the whole order: a subset cycle whose subset missed its failure is never seen failing,
-- and its detection shares are relative to the tests that ran. A confidence target and the confidence
-- rows of GET .../subsets read only these. Rows before version 11 are 1 (nothing could say otherwise).
ALTER TABLE cycle_detections ADD COLUMN ran_everything INTEGER NOT NULL DEFAULT 1
  CHECK (ran_everything = 0 OR ran_everything = 1);
-- The read still walks a project's failing cycles newest first by the partial index cycles_failing (schema
-- 9), joining cycle_detections by its primary key and skipping rows with ran_everything = 0; a column on
-- another table cannot narrow that partial index.
