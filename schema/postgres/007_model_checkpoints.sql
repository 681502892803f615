-- qprio PostgreSQL schema version 7 (SQLite's version 12): the model as a checkpoint plus the deltas of
-- the cycles after it. Same tables, columns and meanings as schema/sqlite/012_model_checkpoints.sql: a
-- commit no longer rewrites the whole model blob (70-130 KB) but, on most cycles, keeps the bytes its
-- training changed (about 10 KB, opaque to the store) on its own cycle row; the whole blob is written as
-- a checkpoint now and then. A load reads the checkpoint and every cycle's delta after it, oldest first.
-- model_checkpoints: the project's model as of cycle `seq` (0: before any cycle), model version `version`.
CREATE TABLE model_checkpoints (
  project_id BIGINT PRIMARY KEY REFERENCES projects(id) ON DELETE CASCADE,
  model_blob BYTEA  NOT NULL,  -- serialized qprio::tcp::AgentModel
  version    BIGINT NOT NULL CHECK (version >= 0),
  seq        BIGINT NOT NULL CHECK (seq >= 0),
  updated_at BIGINT NOT NULL
);
-- Like models.model_blob before it: hardly compressible, stored out of line without pglz trying to.
ALTER TABLE model_checkpoints ALTER COLUMN model_blob SET STORAGE EXTERNAL;
-- Every stored model becomes the checkpoint as of the project's newest cycle: it was trained on all of
-- them, so no cycle's delta is replayed onto it.
INSERT INTO model_checkpoints (project_id, model_blob, version, seq, updated_at)
  SELECT m.project_id, m.model_blob, m.version,
         COALESCE((SELECT MAX(c.seq) FROM cycles c WHERE c.project_id = m.project_id), 0), m.updated_at
    FROM models m;
-- The models row keeps the current version, hyperparameters and cycles seen: the row every commit locks
-- and checks. Dropping a column rewrites nothing; the old blobs' TOAST rows go with the row versions the
-- next commits replace (vacuum reclaims them).
ALTER TABLE models DROP COLUMN model_blob;
-- cycles.model_delta: the model delta this cycle's training made; NULL when the cycle wrote a checkpoint
-- instead, once a later checkpoint superseded it, and on every cycle before version 7. A NULL column
-- with no default: no table rewrite.
ALTER TABLE cycles ADD COLUMN model_delta BYTEA;
ALTER TABLE cycles ALTER COLUMN model_delta SET STORAGE EXTERNAL;
