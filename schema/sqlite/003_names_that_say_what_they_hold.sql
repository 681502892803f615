-- qprio schema version 3: names that say what the rows hold.
-- models.q_table held the whole serialized model (both Q-tables, their visit counts and the agent's
-- configuration), not a Q-table: it is models.model_blob. test_features held each test's rolling
-- history (TestHistory), while "features" in the API means user-supplied metrics: it is
-- test_histories. Renames only; SQLite rewrites the references in place, no row is copied.
ALTER TABLE models RENAME COLUMN q_table TO model_blob;
ALTER TABLE test_features RENAME TO test_histories;
