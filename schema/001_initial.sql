-- Interim first migration; the storage layer's owner replaces it with the real schema.
CREATE TABLE IF NOT EXISTS qprio_meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
