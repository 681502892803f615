-- qprio schema version 7: a test's last-seen cycle is written with its history row, not on its `tests`
-- row. Each commit used to rewrite two rows per test of the cycle (the history and tests.last_seen_seq);
-- now a test with a history in the cycle gets only its history rewritten, whose `seen_seq` says the
-- latest cycle that wrote the row together with a result of the test (0: none, as for every row
-- written before this version). tests.last_seen_seq stays: it keeps what older versions recorded and is
-- still written for a result without a history in its cycle (which the daemon never sends). A test's
-- last-seen cycle is the larger of the two (sequence numbers only grow). No data moves: the column is
-- added with its default, and the old values stay where the readers look for them.
ALTER TABLE test_histories ADD COLUMN seen_seq INTEGER NOT NULL DEFAULT 0;
