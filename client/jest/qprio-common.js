'use strict';
// Shared by qprio-sequencer.js and qprio-reporter.js: configuration from the environment, one JSON
// request to qpriod (Node's http/https only), test ids (the file path relative to Jest's rootDir,
// with '/' separators), the time budget syntax of `qprio --time-budget`, and git (the change since a
// base revision, the checkout's top level) run without a shell.
const childProcess = require('child_process');
const http = require('http');
const https = require('https');
const fs = require('fs');
const path = require('path');

function config() {
  const env = process.env;
  return {
    server: env.QPRIO_SERVER || '',
    project: env.QPRIO_PROJECT || '',
    cycle: env.QPRIO_CYCLE || '',
    token: env.QPRIO_TOKEN || '',
    budget: env.QPRIO_TIME_BUDGET || '',
    timeout: Number(env.QPRIO_TIMEOUT || 5),
    strict: env.QPRIO_STRICT === '1' || env.QPRIO_STRICT === 'true',
    changedSince: env.QPRIO_CHANGED_SINCE || defaultChangedSince(env),
  };
}

// The base a CI names for the change under test: a GitHub Actions pull request's base branch (as
// actions/checkout fetches it, origin/<base>), a GitLab merge request's diff base; else ''.
function defaultChangedSince(env) {
  if (env.GITHUB_BASE_REF) return 'origin/' + env.GITHUB_BASE_REF;
  return env.CI_MERGE_REQUEST_DIFF_BASE_SHA || '';
}

// A merge base in a large repository on a cold disk takes seconds: never less than 10 s.
function gitTimeoutMs(cfg) {
  return Math.max(10, cfg.timeout > 0 ? cfg.timeout : 5) * 1000;
}

function runGit(args, cwd, cfg) {
  return childProcess.spawnSync('git', args, {cwd, timeout: gitTimeoutMs(cfg), maxBuffer: 64 * 1024 * 1024,
                                              stdio: ['ignore', 'pipe', 'pipe']});
}

// {files} for `git diff --name-only REV...HEAD` in cwd (repository-relative paths), or {problem} (one
// line) when git fails: no checkout, a shallow clone without REV, git missing.
function gitChangedFiles(rev, cwd, cfg) {
  const command = `git diff --name-only ${rev}...HEAD`;
  if (!rev || rev.startsWith('-')) return {problem: `QPRIO_CHANGED_SINCE '${rev}' is not a revision`};
  // -z: raw NUL-separated paths (no quoting of unusual names); diff.relative=false: paths from the top
  // level whatever the user's config says.
  const run = runGit(['-c', 'diff.relative=false', 'diff', '--name-only', '-z', '--no-color', `${rev}...HEAD`, '--'],
                     cwd, cfg);
  if (run.error) {
    const why = run.error.code === 'ETIMEDOUT' ? `git did not finish within ${gitTimeoutMs(cfg) / 1000} s`
                                               : `cannot run git: ${run.error.code || run.error.message}`;
    return {problem: `${command}: ${why}`};
  }
  if (run.status !== 0) {
    const said = String(run.stderr || '').trim().split('\n')[0];
    let problem = `${command}: git exited with status ${run.status}${said ? ': ' + said : ''}`;
    const shallow = runGit(['rev-parse', '--is-shallow-repository'], cwd, cfg);
    if (shallow.status === 0 && String(shallow.stdout).startsWith('true'))
      problem += ` (a shallow clone: fetch ${rev} and the history down to the merge base, see docs/CI.md)`;
    return {problem};
  }
  return {files: run.stdout.toString('utf8').split('\0').filter(f => f !== '')};
}

const MAX_CHANGED_FILES = 100000;  // qpriod's bounds for changed_files: beyond them it refuses the whole request
const MAX_CHANGED_FILE_BYTES = 4096;

// {files, why}: repeats merged, paths longer than qpriod takes left out, and a list still over its limit
// left out entirely (files null: a change that large says nothing about one test). Bytes git printed
// that are not UTF-8 arrive as U+FFFD, which qpriod takes.
function fitChangedFiles(files) {
  const fitting = files.filter(f => Buffer.byteLength(f, 'utf8') <= MAX_CHANGED_FILE_BYTES);
  const kept = [...new Set(fitting)];
  const why = [];
  const dropped = files.length - fitting.length;
  if (dropped) why.push(`${dropped} changed paths longer than ${MAX_CHANGED_FILE_BYTES} bytes left out`);
  if (kept.length > MAX_CHANGED_FILES) {
    why.push(`${kept.length} changed files are more than qpriod reads (${MAX_CHANGED_FILES}), so none are sent`);
    return {files: null, why: why.join('; ')};
  }
  return {files: kept, why: why.join('; ')};
}

// The checkout's top level (a real path), or null outside one.
function gitTopLevel(cwd, cfg) {
  const run = runGit(['rev-parse', '--show-toplevel'], cwd, cfg);
  const top = run.status === 0 ? String(run.stdout).trim() : '';
  try {
    return top ? fs.realpathSync(top) : null;
  } catch (e) {
    return null;
  }
}

// The real path (git names the top level by it), or the path itself when it is gone.
function realOrSame(p) {
  if (!p) return p;
  try {
    return fs.realpathSync(p);
  } catch (e) {
    return p;
  }
}

// A test file's path relative to the checkout's top level (else to rootDir), '/' separators.
function repositoryPath(top, rootDir, file) {
  const real = realOrSame(file);
  for (const base of [top, realOrSame(rootDir)]) {
    if (!base) continue;
    const rel = path.relative(base, real);
    if (rel && rel !== '..' && !rel.startsWith('..' + path.sep) && !path.isAbsolute(rel))
      return rel.split(path.sep).join('/');
  }
  return null;
}

// Seconds for 90s, 10m, 1h30m, 1.5h, 500ms or a bare number (0 allowed); null when malformed.
function parseDuration(text) {
  const units = {h: [3600, 4], m: [60, 3], s: [1, 2], ms: [0.001, 1]};
  const s = String(text).trim();
  if (s === '') return null;
  const re = /(\d+(?:\.\d*)?|\.\d+)(ms|h|m|s)?/y;
  let pos = 0, total = 0, last = 5;
  while (pos < s.length) {
    re.lastIndex = pos;
    const m = re.exec(s);
    if (!m) return null;
    const [scale, rank] = m[2] ? units[m[2]] : [1, 0];
    if (rank >= last || (!m[2] && last !== 5)) return null;
    last = rank;
    total += Number(m[1]) * scale;
    pos = re.lastIndex;
  }
  return total;
}

// Each test's expected seconds from recent cycles, newest first (an array of Map test -> seconds): the
// median of its last three durations, qpriod's own estimate; unknown tests cost the mean of the others.
function expectedDurations(cyclesNewestFirst) {
  const seen = new Map();
  for (const cycle of cyclesNewestFirst) {
    for (const [test, d] of cycle) {
      if (!seen.has(test)) seen.set(test, []);
      const runs = seen.get(test);
      if (runs.length < 3) runs.push(d);
    }
  }
  const expected = new Map();
  let sum = 0;
  for (const [test, runs] of seen) {
    runs.sort((a, b) => a - b);
    const median = runs.length === 2 ? (runs[0] + runs[1]) / 2 : runs[Math.floor(runs.length / 2)];
    expected.set(test, median);
    sum += median;
  }
  return {expected, unknown: expected.size ? sum / expected.size : 0};
}

// Knapsack-style fill in priority order: every test whose expected duration still fits what is left
// of the budget (a sum of expected durations). Never empty.
function fillBudget(order, expected, unknown, budget) {
  const limit = budget * (1 + 1e-12) + 1e-12;
  let used = 0;
  const chosen = [];
  for (const test of order) {
    const d = expected.has(test) ? expected.get(test) : unknown;
    if (used + d <= limit) {
      chosen.push(test);
      used += d;
    }
  }
  if (chosen.length === 0 && order.length > 0) return {chosen: [order[0]], forced: true};
  return {chosen, forced: false};
}

// The project's recent durations through the API (GET .../evaluation, GET .../cycles/{id}).
async function recentDurations(cfg) {
  const base = `/api/v1/projects/${encodeURIComponent(cfg.project)}`;
  let evaluation;
  try {
    evaluation = (await request(cfg, 'GET', `${base}/evaluation?limit=5`)).body;
  } catch (e) {
    if (e.status === 404) return {expected: new Map(), unknown: 0};  // no history yet
    throw e;
  }
  const cycles = [];
  const list = Array.isArray(evaluation && evaluation.cycles) ? evaluation.cycles : [];
  for (const entry of [...list].reverse()) {
    if (!entry || typeof entry.cycle !== 'string') continue;
    const stored = (await request(cfg, 'GET', `${base}/cycles/${encodeURIComponent(entry.cycle)}`)).body;
    const durations = new Map();
    for (const r of Array.isArray(stored && stored.results) ? stored.results : []) {
      if (r && r.verdict !== 'skipped' && typeof r.duration === 'number') durations.set(r.test, r.duration);
    }
    cycles.push(durations);
  }
  return expectedDurations(cycles);
}

function testId(rootDir, file) {
  return path.relative(rootDir, file).split(path.sep).join('/');
}

// Resolves to {status, body}; rejects with an Error whose message is one line.
function request(cfg, method, apiPath, body) {
  return new Promise((resolve, reject) => {
    let base = cfg.server.includes('://') ? cfg.server : 'http://' + cfg.server;
    base = base.replace(/\/+$/, '');
    let url;
    try {
      url = new URL(base + apiPath);
    } catch (e) {
      reject(new Error(`bad qpriod URL ${cfg.server}`));
      return;
    }
    const data = body === undefined ? null : Buffer.from(JSON.stringify(body), 'utf8');
    const headers = {Accept: 'application/json'};
    if (data) {
      headers['Content-Type'] = 'application/json';
      headers['Content-Length'] = data.length;
    }
    if (cfg.token) headers.Authorization = 'Bearer ' + cfg.token;
    const lib = url.protocol === 'https:' ? https : http;
    const timeoutMs = (cfg.timeout > 0 ? cfg.timeout : 5) * 1000;
    const req = lib.request(url, {method, headers, timeout: timeoutMs}, res => {
      const chunks = [];
      res.on('data', c => chunks.push(c));
      res.on('end', () => {
        const text = Buffer.concat(chunks).toString('utf8');
        let json = null;
        try {
          json = JSON.parse(text);
        } catch (e) {
          json = null;
        }
        if (res.statusCode < 200 || res.statusCode >= 300) {
          const err = json && json.error ? `${json.error.code}: ${json.error.message}` : '';
          reject(Object.assign(new Error(`qpriod at ${base} answered ${res.statusCode} ${err}`.trim()),
                               {status: res.statusCode}));
        } else if (json === null) {
          reject(new Error(`qpriod at ${base} answered something that is not JSON`));
        } else {
          resolve({status: res.statusCode, body: json});
        }
      });
      res.on('error', e => reject(new Error(`cannot reach qpriod at ${base}: ${e.message}`)));
    });
    const unreachable = message => Object.assign(new Error(message), {unreachable: true});
    req.on('timeout', () => req.destroy(new Error(`no answer within ${timeoutMs / 1000} s`)));
    req.on('error', e => reject(unreachable(`cannot reach qpriod at ${base}: ${e.message}`)));
    if (data) req.write(data);
    req.end();
  });
}

function say(line) {
  process.stderr.write(line + '\n');
}

module.exports = {config, parseDuration, testId, request, say, expectedDurations, fillBudget, recentDurations,
                  defaultChangedSince, gitChangedFiles, fitChangedFiles, gitTopLevel, repositoryPath};
