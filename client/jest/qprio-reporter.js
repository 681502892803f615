'use strict';
// qprio's Jest reporter: posts one result per test file to qpriod when the run completes.
// The id is the file path relative to Jest's rootDir ('/' separators), the same as the sequencer's.
//   failed   a test in the file failed
//   error    the file could not run (it threw at load time, a syntax error, a failing hook: Jest's
//            "Test suite failed to run")
//   skipped  every test in the file was skipped (test.skip) or only declared, without a body (Jest's test.todo)
//   passed   otherwise
// The duration is the file's run time, and `file` the test file's path relative to the git checkout's
// top level (else to rootDir), which qpriod matches against a change's files. Configured by
// QPRIO_SERVER, QPRIO_PROJECT, QPRIO_CYCLE
// (nothing is recorded without it), QPRIO_TOKEN. The files' start order is posted as "executed_order",
// so qpriod scores the order Jest ran (its start order with workers), not the one it served. It never changes Jest's exit status: a daemon that
// is down or answers an error costs one warning line.
const {config, testId, request, say, gitTopLevel, repositoryPath} = require('./qprio-common.js');

class QprioReporter {
  constructor(globalConfig) {
    this.rootDir = (globalConfig && globalConfig.rootDir) || process.cwd();
    this.results = [];
    this.started = [];  // test ids in the order the files started
  }

  // Jest 27+ calls onTestFileStart; older ones onTestStart. Either records the start order once.
  onTestFileStart(test) {
    this.noteStart(test);
  }

  onTestStart(test) {
    this.noteStart(test);
  }

  noteStart(test) {
    if (!test || !test.path) return;
    const id = testId((test.context && test.context.config.rootDir) || this.rootDir, test.path);
    if (!this.started.includes(id)) this.started.push(id);
  }

  // The recorded files in the order they started, each once; a file whose start was not seen is left
  // to qpriod, which places it after them.
  executedOrder() {
    const recorded = new Set(this.results.map(r => r.test));
    return this.started.filter(id => recorded.has(id));
  }

  // Asked of git once per run (null outside a checkout: paths are then rootDir-relative).
  topLevel(rootDir) {
    if (this.top === undefined) {
      const cfg = config();
      this.top = cfg.server && cfg.project ? gitTopLevel(rootDir, cfg) : null;  // unconfigured: nothing is posted
    }
    return this.top;
  }

  onTestFileResult(test, testResult) {
    const rootDir = (test && test.context && test.context.config.rootDir) || this.rootDir;
    let verdict = 'passed';
    if (testResult.testExecError || (testResult.failureMessage && testResult.numFailingTests === 0)) {
      verdict = 'error';
    } else if (testResult.numFailingTests > 0) {
      verdict = 'failed';
    } else if (testResult.numPassingTests === 0 && (testResult.numPendingTests > 0 || testResult.numTodoTests > 0)) {
      verdict = 'skipped';
    }
    const stats = testResult.perfStats || {};
    let duration = 0;
    if (typeof stats.runtime === 'number' && stats.runtime > 0) duration = stats.runtime / 1000;
    else if (stats.end > stats.start) duration = (stats.end - stats.start) / 1000;
    const testFile = testResult.testFilePath || test.path;
    const result = {test: testId(rootDir, testFile), verdict, duration};
    const file = repositoryPath(this.topLevel(rootDir), rootDir, testFile);
    if (file) result.file = file;
    this.results.push(result);
  }

  async onRunComplete() {
    const cfg = config();
    if (!cfg.server || !cfg.project || this.results.length === 0) return;
    if (globalThis.__qprioUnreachable) return;  // the sequencer already warned that qpriod does not answer
    if (!cfg.cycle) {
      say('qprio: warning: no cycle id (QPRIO_CYCLE); results not recorded');
      return;
    }
    try {
      const {status, body} = await request(cfg, 'POST', `/api/v1/projects/${encodeURIComponent(cfg.project)}/cycles`,
                                           {cycle: cfg.cycle, results: this.results,
                                            executed_order: this.executedOrder()});
      say(`qprio: recorded ${body.tests} test files (${body.failures} failures) for cycle ${cfg.cycle} of project ` +
          `${cfg.project}, model version ${body.model_version}` + (status === 200 ? ' (already recorded, unchanged)' : ''));
    } catch (e) {
      say(`qprio: warning: ${e.message}; results not recorded`);
    }
  }
}

module.exports = QprioReporter;
