'use strict';
// qprio's Jest test sequencer: runs the test files in the order qpriod answers and, with a subset,
// only the files qpriod selected (it answers them first: order[:selected] runs, at least one):
// QPRIO_TIME_BUDGET (the sum of the files' expected durations, 10m; or a share of the suite's, 20%),
// QPRIO_CONFIDENCE (90% or 0.9), QPRIO_FULL_EVERY=N (every Nth cycle runs everything), QPRIO_FULL=1 or
// "[qprio full]" in the commit message (run everything now). One line says what the subset rests on.
//
//   QPRIO_SERVER=... QPRIO_PROJECT=... QPRIO_CYCLE=... npx jest \
//     --testSequencer=/usr/local/share/qprio/jest/qprio-sequencer.js \
//     --reporters=default --reporters=/usr/local/share/qprio/jest/qprio-reporter.js
//
// CommonJS, Node built-ins only. Jest's default sequencer (@jest/test-sequencer) is resolved from the
// project's own Jest, not from here, and used for everything but the order (sharding, --onlyFailures,
// its timing cache) and as the order whenever qpriod cannot answer: then one warning line is printed
// and every test runs (QPRIO_STRICT=1 fails the run instead). Test ids are the file paths relative
// to the project's rootDir, the same ids qprio-reporter.js records.
//
// QPRIO_CHANGED_SINCE=REV (default: on a GitHub Actions pull request origin/$GITHUB_BASE_REF, on a GitLab
// merge request $CI_MERGE_REQUEST_DIFF_BASE_SHA) sends the files of `git diff --name-only REV...HEAD`
// as the change. When git fails (no checkout, a shallow clone without REV) one warning line is printed
// and the files are ordered without it, also under QPRIO_STRICT: the change list is an optimisation.
const path = require('path');
const {config, subsetFields, fullRunReason, gitCommitMessage, describeSelection, testId, request, say,
       gitChangedFiles, fitChangedFiles} = require('./qprio-common.js');

function loadDefaultSequencer(rootDir) {
  // @jest/test-sequencer is a dependency of jest-config, which every Jest install has; resolving it
  // through jest-config from the project works whether or not the package manager hoisted it.
  for (const from of [rootDir, process.cwd()]) {
    try {
      const jestConfig = require.resolve('jest-config', {paths: [from]});
      const seq = require(require.resolve('@jest/test-sequencer', {paths: [path.dirname(jestConfig)]}));
      return seq.default || seq;
    } catch (e) {
      // try the next place
    }
  }
  return null;
}

class QprioSequencer {
  constructor(options) {
    const ctx = options && options.contexts && options.contexts[0];
    this.rootDir = (ctx && ctx.config && ctx.config.rootDir) ||
        (options && options.globalConfig && options.globalConfig.rootDir) || process.cwd();
    const Base = loadDefaultSequencer(this.rootDir);
    this.base = Base ? new Base(options) : null;
  }

  shard(tests, options) {
    if (this.base) return this.base.shard(tests, options);
    const size = Math.ceil(tests.length / options.shardCount);
    return [...tests].sort((a, b) => (a.path < b.path ? -1 : a.path > b.path ? 1 : 0))
        .slice(size * (options.shardIndex - 1), size * options.shardIndex);
  }

  allFailedTests(tests) {
    return this.base ? this.base.allFailedTests(tests) : tests;
  }

  cacheResults(tests, results) {
    if (this.base) this.base.cacheResults(tests, results);
  }

  async defaultOrder(tests) {
    if (this.base) return this.base.sort(tests);
    return [...tests].sort((a, b) => (a.path < b.path ? -1 : a.path > b.path ? 1 : 0));
  }

  async sort(tests) {
    const cfg = config();
    if (!cfg.server || !cfg.project || tests.length === 0) {
      if (cfg.strict && (!cfg.server || !cfg.project))
        throw new Error('qprio: QPRIO_SERVER and QPRIO_PROJECT must be set (QPRIO_STRICT)');
      return this.defaultOrder(tests);
    }
    const asked = subsetFields(cfg);  // throws for a bad value: a usage error fails the run
    const subset = ['time_budget', 'time_share', 'confidence'].some(k => k in asked);
    const byId = new Map();
    for (const t of tests) byId.set(testId((t.context && t.context.config.rootDir) || this.rootDir, t.path), t);
    const ids = [...byId.keys()];
    let answer;
    try {
      if (byId.size !== tests.length) throw new Error('two test files have the same id');
      const body = {tests: ids};
      if (cfg.cycle) body.cycle = cfg.cycle;
      Object.assign(body, asked);
      const full = fullRunReason(cfg.full, null) || fullRunReason('', gitCommitMessage(this.rootDir, cfg));
      if (full) Object.assign(body, {full: true, full_reason: full});
      if (cfg.changedSince) {
        const change = gitChangedFiles(cfg.changedSince, this.rootDir, cfg);
        if (change.files) {
          const fit = fitChangedFiles(change.files);
          if (fit.why) say(`qprio: warning: ${fit.why}`);
          if (fit.files) body.changed_files = fit.files;
        } else {
          say(`qprio: warning: ${change.problem}; ordering without changed files`);
        }
      }
      answer = (await request(cfg, 'POST', `/api/v1/projects/${encodeURIComponent(cfg.project)}/prioritize`, body)).body;
      const order = answer && answer.order;
      if (!Array.isArray(order) || order.length !== ids.length || !order.every(id => byId.has(id)) ||
          new Set(order).size !== ids.length)
        throw new Error("qpriod's answer is not an order of the test files");
    } catch (e) {
      if (cfg.strict) throw new Error(`qprio: ${e.message} (QPRIO_STRICT)`);
      let consequence = "running Jest's own order" + (subset ? ', without the subset' : '');
      if (e.unreachable) {
        // The reporter (same process) then does not try again: one warning line in all.
        globalThis.__qprioUnreachable = true;
        if (cfg.cycle) consequence += '; results will not be recorded';
      }
      say(`qprio: warning: ${e.message}; ${consequence}`);
      return this.defaultOrder(tests);
    }
    const order = answer.order;
    let line = `qprio: ${ids.length} test files ordered by project ${cfg.project} (model version ${answer.model_version}, ` +
        `${ids.length - (answer.unknown_tests || 0)} known)`;
    // qpriod selects: order[:selected] runs (never none of a non-empty order).
    let selected = order.length;
    if (Number.isInteger(answer.selected) && answer.selected >= 0) selected = Math.max(1, Math.min(answer.selected, order.length));
    else if (subset) say('qprio: warning: qpriod\'s answer has no "selected" (a qpriod older than this subset?); running every file');
    if (selected < order.length) line += `; ${selected} selected, ${order.length - selected} not run`;
    say(line);
    const said = describeSelection(asked, answer, selected, order.length, 'test files');
    if (said) say(`qprio: ${said}`);
    if ((answer.unknown_tests || 0) === ids.length && (answer.model_version || 0) > 0)
      say(`qprio: warning: none of the ${ids.length} test files is known to project ${cfg.project} although it has history; were earlier cycles recorded with other ids?`);
    return order.slice(0, selected).map(id => byId.get(id));
  }
}

module.exports = QprioSequencer;
