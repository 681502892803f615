-- qprio PostgreSQL schema version 5 (SQLite's version 10): the order a cycle's tests actually ran
-- (cycles.executed_order, a JSON array of test names; NULL: the POST gave none), and evaluations.source
-- 'executed' for a cycle scored with it. Same meanings as schema/sqlite/010_executed_order.sql. A column
-- added as NULL and a constraint replaced: no table rewrite (the new CHECK only scans the rows).
ALTER TABLE cycles ADD COLUMN executed_order TEXT;
ALTER TABLE evaluations DROP CONSTRAINT evaluations_source_check;
ALTER TABLE evaluations ADD CONSTRAINT evaluations_source_check CHECK (source IN ('served', 'model', 'executed'));
