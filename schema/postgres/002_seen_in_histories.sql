-- qprio PostgreSQL schema version 2 (SQLite's version 7): a test's last-seen cycle is written with its
-- history row, not on its `tests` row. Each commit used to rewrite two rows per test of the cycle (the
-- history and tests.last_seen_seq: about 9 ms of a 1,000-test commit); now a test with a history in the
-- cycle gets only its history rewritten, whose `seen_seq` says the latest cycle that wrote the row
-- together with a result of the test (0: none, as for every row written before this version).
-- tests.last_seen_seq stays: it keeps what version 1 recorded and is still written for a result without
-- a history in its cycle (which the daemon never sends). A test's last-seen cycle is the larger of the
-- two (sequence numbers only grow). A constant default: no table rewrite, no data moves.
ALTER TABLE test_histories ADD COLUMN seen_seq BIGINT NOT NULL DEFAULT 0;
