-- qprio schema version 8: what each cycle's change touched, and what the project learned from changes.
-- cycles.changed_files: the repository-relative files the cycle's change touched (a JSON array of
-- strings, sorted and distinct), as the POST gave them or, when it gave none, as the prioritize call
-- that served the cycle's order did; NULL when neither did (every cycle before version 8).
-- cycles.changed_file_count: their number, so the dashboard's series counts them without parsing.
ALTER TABLE cycles ADD COLUMN changed_files TEXT;
ALTER TABLE cycles ADD COLUMN changed_file_count INTEGER NOT NULL DEFAULT 0 CHECK (changed_file_count >= 0);
-- The changed files a prioritize call with a cycle id ranked with, kept with the order it served, so
-- the later POST of that cycle need not repeat them. NULL: none given.
ALTER TABLE served_orders ADD COLUMN changed_files TEXT;
-- Whether the cycle's changed files moved the order it was evaluated with (the model's order with the
-- changes against its order without them). NULL for a cycle without changed files.
ALTER TABLE evaluations ADD COLUMN change_moved_order INTEGER
  CHECK (change_moved_order IS NULL OR change_moved_order = 0 OR change_moved_order = 1);
-- The project's change evidence (serialized qprio::tcp::ChangeEvidence: co-failures per changed file and
-- directory) as a checkpoint: what the cycles up to `seq` taught it. Its own table, not a column of the
-- models row: the blob grows to megabytes, and SQLite rewrites a whole row (overflow pages included) on
-- every update of any of its columns, so a column beside the model would be rewritten by every commit.
-- Written in a cycle's transaction every few cycles that taught it something (server/service/project_model.h);
-- each later cycle with changed files keeps what it taught on its own row, cycles.change_failures (the
-- prioritizer's test ids of its real failures, a JSON array; NULL for a cycle without changed files),
-- which a load replays onto the checkpoint. Independent of the raw results, which retention may remove.
CREATE TABLE change_evidence (
  project_id INTEGER PRIMARY KEY REFERENCES projects(id) ON DELETE CASCADE,
  evidence   BLOB    NOT NULL,  -- empty: nothing learned (a repaired project without changes)
  seq        INTEGER NOT NULL CHECK (seq >= 0),
  updated_at INTEGER NOT NULL
);
ALTER TABLE cycles ADD COLUMN change_failures TEXT;
-- Each history row's test id in the prioritizer that wrote it (Prioritizer::TestId: 0, 1, ... in the order
-- the project's tests were first learned). The change evidence names tests by these ids, so a restart
-- must give every test the id it had: histories are read back in this order. Until now a restart
-- gave ids in name order, which is what the rows get here; from now on a commit writes the live id.
ALTER TABLE test_histories ADD COLUMN model_id INTEGER NOT NULL DEFAULT 0 CHECK (model_id >= 0);
UPDATE test_histories SET model_id = n.id
  FROM (SELECT f.test_id, row_number() OVER (PARTITION BY t.project_id ORDER BY t.name) - 1 AS id
          FROM test_histories f JOIN tests t ON t.id = f.test_id) AS n
 WHERE n.test_id = test_histories.test_id;
