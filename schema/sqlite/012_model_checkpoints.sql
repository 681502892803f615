-- qprio schema version 12: the model as a checkpoint plus the deltas of the cycles after it.
-- Until now every commit rewrote models.model_blob, the whole serialized qprio::tcp::AgentModel (70-130 KB
-- for a project of 1,000 tests): about 30 WAL frames per commit and most of the commit's cost. The model
-- is now stored as a checkpoint (the whole blob, written every few cycles) and, on each cycle row after
-- it, the bytes of what that cycle's training changed (about 10 KB; written and decoded by core, opaque
-- to the store). A load reads the checkpoint and every cycle's delta after it, oldest first.
-- model_checkpoints: the project's model as of cycle `seq` (0: before any cycle), model version `version`.
-- Its own table, as change_evidence (schema 8): SQLite rewrites a whole row, overflow pages included, on
-- every update of any of its columns, and the models row is updated by every commit.
CREATE TABLE model_checkpoints (
  project_id INTEGER PRIMARY KEY REFERENCES projects(id) ON DELETE CASCADE,
  model_blob BLOB    NOT NULL,  -- serialized qprio::tcp::AgentModel
  version    INTEGER NOT NULL CHECK (version >= 0),
  seq        INTEGER NOT NULL CHECK (seq >= 0),
  updated_at INTEGER NOT NULL
);
-- Every stored model becomes the checkpoint as of the project's newest cycle: it was trained on all of
-- them, so no cycle's delta is replayed onto it.
INSERT INTO model_checkpoints (project_id, model_blob, version, seq, updated_at)
  SELECT m.project_id, m.model_blob, m.version,
         COALESCE((SELECT MAX(c.seq) FROM cycles c WHERE c.project_id = m.project_id), 0), m.updated_at
    FROM models m;
-- The models row keeps the current version, hyperparameters and cycles seen: the small row the version
-- check of every commit reads. (SQLite 3.35 and later drop a column by rewriting the table.)
ALTER TABLE models DROP COLUMN model_blob;
-- cycles.model_delta: the model delta this cycle's training made; NULL when the cycle wrote a checkpoint
-- instead, once a later checkpoint superseded it (that commit clears the deltas after the previous
-- checkpoint), and on every cycle before version 12.
ALTER TABLE cycles ADD COLUMN model_delta BLOB;
