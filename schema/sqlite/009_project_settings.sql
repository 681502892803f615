-- qprio schema version 9: per-project settings, and a fast path to a project's newest failing cycles.
-- project_settings.full_every: every Nth cycle of the project selects every test (0 = never), the
-- default a prioritize request without "full_every" gets (PUT .../settings); no row: the daemon's
-- --full-every. One row per project, removed with it.
CREATE TABLE project_settings (
  project_id INTEGER PRIMARY KEY REFERENCES projects(id) ON DELETE CASCADE,
  full_every INTEGER NOT NULL CHECK (full_every >= 0 AND full_every <= 100000),
  updated_at INTEGER NOT NULL
);
-- A confidence target and GET .../subsets read the project's newest N failing cycles: without this index
-- the read walks back through every passing cycle in between. Only failing cycles are indexed, so a
-- commit of a passing cycle does not touch it.
CREATE INDEX cycles_failing ON cycles (project_id, seq) WHERE failures > 0;
