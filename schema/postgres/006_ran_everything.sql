-- qprio PostgreSQL schema version 6 (SQLite's version 11): cycle_detections.ran_everything, whether the
-- evaluated cycle ran every test it was asked about (no served order, or every test of the served order
-- among its results, skipped ones counting). Same meaning as schema/sqlite/011_ran_everything.sql: a
-- confidence target and the confidence rows of GET .../subsets read only cycles that ran everything.
-- A column with a constant default: no table rewrite; rows before version 6 are true.
ALTER TABLE cycle_detections ADD COLUMN ran_everything BOOLEAN NOT NULL DEFAULT true;
