-- qprio PostgreSQL schema version 4 (SQLite's version 9): per-project settings (full_every: every Nth
-- cycle selects every test, 0 = never; no row: the daemon's --full-every) and the partial index of
-- failing cycles the confidence target and GET .../subsets read by. Same meanings as
-- schema/sqlite/009_project_settings.sql.
CREATE TABLE project_settings (
  project_id BIGINT  PRIMARY KEY REFERENCES projects(id) ON DELETE CASCADE,
  full_every INTEGER NOT NULL CHECK (full_every >= 0 AND full_every <= 100000),
  updated_at BIGINT  NOT NULL
);
CREATE INDEX cycles_failing ON cycles (project_id, seq) WHERE failures > 0;
