-- qprio schema version 4: the shadow baseline. Every evaluated cycle is also scored with the order a
-- simple history rule (named in `baseline`, today 'latest_failure') would have given from the same
-- history, so each project shows whether qprio beats it; plus the test time spent until the first
-- failure, for both orders. Rows written before version 4 keep NULL in the new columns.
ALTER TABLE evaluations ADD COLUMN first_failure_seconds REAL
  CHECK (first_failure_seconds IS NULL OR first_failure_seconds >= 0);
ALTER TABLE evaluations ADD COLUMN baseline TEXT;
ALTER TABLE evaluations ADD COLUMN baseline_apfd REAL
  CHECK (baseline_apfd IS NULL OR baseline_apfd BETWEEN -1e-9 AND 1.000000001);
ALTER TABLE evaluations ADD COLUMN baseline_apfdc REAL
  CHECK (baseline_apfdc IS NULL OR baseline_apfdc BETWEEN -1e-9 AND 1.000000001);
ALTER TABLE evaluations ADD COLUMN baseline_nrpa REAL
  CHECK (baseline_nrpa IS NULL OR baseline_nrpa BETWEEN -1e-9 AND 1.000000001);
ALTER TABLE evaluations ADD COLUMN baseline_first_failure_seconds REAL
  CHECK (baseline_first_failure_seconds IS NULL OR baseline_first_failure_seconds >= 0);
