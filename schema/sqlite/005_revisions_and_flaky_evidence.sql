-- qprio schema version 5: the commit a cycle tested, and the evidence that calls a test flaky.
-- A test is flaky when it both failed and passed on the same code: its reruns disagreed inside one
-- cycle (results.flaky, stored since version 1), or two cycles of the same revision disagree on it.
-- cycles.revision is optional (cycles posted without one, and all cycles before version 5, are NULL).
ALTER TABLE cycles ADD COLUMN revision TEXT
  CHECK (revision IS NULL OR length(CAST(revision AS BLOB)) BETWEEN 1 AND 256);
-- The earlier cycles of a revision, looked up when a cycle of the same revision commits. Partial: most
-- projects post no revision and pay nothing.
CREATE INDEX cycles_by_revision ON cycles (project_id, revision) WHERE revision IS NOT NULL;
-- The rerun-disagreement evidence of the newest cycles without reading all their results: only the
-- rare flaky rows are in it, so committing an ordinary result does not touch it.
CREATE INDEX results_flaky ON results (cycle_id, test_id) WHERE flaky = 1;
-- Each result's count of the test's earlier runs (cycles in which it ran, skips excluded), so a test's
-- runs in a window of cycles is its current count minus that of its first result in the window: one
-- lookup instead of one per cycle of the window (results have no index by test, see schema 2).
-- NULL on rows written before version 5.
ALTER TABLE results ADD COLUMN runs_before INTEGER CHECK (runs_before IS NULL OR runs_before >= 0);
-- One row per test whose verdict in `cycle_id` (failed or passed) disagrees with its verdict in
-- `other_cycle_id`, the newest earlier cycle of the same revision that ran it. Written in the
-- transaction of the later cycle; both cycles cascade.
CREATE TABLE revision_disagreements (
  cycle_id       INTEGER NOT NULL REFERENCES cycles(id) ON DELETE CASCADE,
  test_id        INTEGER NOT NULL,  -- tests(id) of the cycle's project (see schema 2)
  other_cycle_id INTEGER NOT NULL REFERENCES cycles(id) ON DELETE CASCADE,
  PRIMARY KEY (cycle_id, test_id)
) WITHOUT ROWID;
-- The cascade from other_cycle_id looks rows up by it.
CREATE INDEX revision_disagreements_by_other ON revision_disagreements (other_cycle_id);
