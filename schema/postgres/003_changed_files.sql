-- qprio PostgreSQL schema version 3 (SQLite's version 8): what each cycle's change touched, and what the
-- project learned from changes. Same tables, columns and meanings as schema/sqlite/008_changed_files.sql:
-- cycles.changed_files (JSON array of the cycle's changed files, sorted and distinct; NULL: none), their
-- count and cycles.change_failures (the test ids of its real failures, the evidence's log),
-- served_orders.changed_files (the files a prioritize call ranked with), per evaluation whether the
-- changes moved the evaluated order (NULL without changes), the change_evidence checkpoint table and each
-- history row's test id in the prioritizer. Columns added with constant defaults or NULL: no table
-- rewrite; only test_histories.model_id is filled in for existing rows.
ALTER TABLE cycles ADD COLUMN changed_files TEXT;
ALTER TABLE cycles ADD COLUMN changed_file_count INTEGER NOT NULL DEFAULT 0 CHECK (changed_file_count >= 0);
ALTER TABLE cycles ADD COLUMN change_failures TEXT;
ALTER TABLE served_orders ADD COLUMN changed_files TEXT;
ALTER TABLE evaluations ADD COLUMN change_moved_order SMALLINT
  CHECK (change_moved_order IS NULL OR change_moved_order IN (0, 1));
CREATE TABLE change_evidence (
  project_id BIGINT PRIMARY KEY REFERENCES projects(id) ON DELETE CASCADE,
  evidence   BYTEA  NOT NULL,
  seq        BIGINT NOT NULL CHECK (seq >= 0),
  updated_at BIGINT NOT NULL
);
-- Like model_blob: out of line, without pglz trying to compress it on every checkpoint.
ALTER TABLE change_evidence ALTER COLUMN evidence SET STORAGE EXTERNAL;
-- Each history row's test id in the prioritizer that wrote it (see SQLite schema 8): restored histories
-- are read in this order, so the change evidence's test ids keep naming the same tests. Existing rows
-- get the name order a restart used to give.
ALTER TABLE test_histories ADD COLUMN model_id BIGINT NOT NULL DEFAULT 0 CHECK (model_id >= 0);
UPDATE test_histories f SET model_id = n.id
  FROM (SELECT h.test_id, row_number() OVER (PARTITION BY t.project_id ORDER BY t.name COLLATE "C") - 1 AS id
          FROM test_histories h JOIN tests t ON t.id = h.test_id) n
 WHERE n.test_id = f.test_id;
